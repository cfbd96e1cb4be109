"""Evaluation of a torch model with the deployed path: the runtime's Predictor (vectoriser, goal sampler,
three-stage decoding) on the :class:`~densetnt.model.torch_backend.TorchBackend`, scored by the runtime's
evaluation (:mod:`densetnt_rt.evaluation`), and loading a checkpoint or bundle for ``densetnt eval``.

torch is imported only where a torch model is built: ``densetnt eval`` on an ONNX pack (and each of its
``--workers`` processes) runs without it (1.6 s and ~200 MB less per process)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from densetnt.train.config import DataConfig
from densetnt_rt.evaluation import evaluate_predictor
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.predictor import ModelSpec, Predictor
from densetnt_rt.scene import Scene

if TYPE_CHECKING:
    import torch

    from densetnt.model.densetnt import DenseTNT


def torch_predictor(
    model: DenseTNT,
    data: DataConfig,
    decode: DecodeConfig,
    device: str | torch.device = "cpu",
    target_threads: int = 1,
) -> Predictor:
    """The runtime's :class:`Predictor` with eager torch in place of onnxruntime (``target_threads``: targets
    predicted side by side on that many threads, all on the one torch backend)."""
    return Predictor({data.agent_type: torch_spec(model, data, decode, device)}, target_threads=target_threads)


def torch_spec(
    model: DenseTNT, data: DataConfig, decode: DecodeConfig, device: str | torch.device = "cpu"
) -> ModelSpec:
    """The :class:`ModelSpec` of ``model`` on eager torch, for one agent type of a :class:`Predictor` (several
    such make a pack's predictor)."""
    from densetnt.model.torch_backend import TorchBackend

    c = model.config
    return ModelSpec(
        agent_type=data.agent_type,
        backend=TorchBackend(model, device),
        vectoriser=data.vectoriser,
        goals=data.goals,
        decode=decode,
        dt_s=c.dt_s,
        future_steps=c.future_steps,
        info={"backend": "torch"},
        horizons_s=c.horizons_s,
        goal_radius_m=c.goal_radius_m,
        map_only=c.map_context == "map",
    )


def evaluate_scenes(
    model: DenseTNT, scenes: Iterable[Scene], data: DataConfig, decode: DecodeConfig, device: str | torch.device = "cpu"
) -> tuple[dict[str, float], int]:
    """Metrics row of ``data.agent_type`` (``{"minADE@3s": ..., "minADE": ..., "mAP": ...}``) and the number of
    targets evaluated."""
    table, counts = evaluate_predictor(torch_predictor(model, data, decode, device), scenes, [data.agent_type])
    return table.get(data.agent_type, {}), counts[data.agent_type]


def load_eval_predictor(
    path: str | Path, decode_overrides: list[str], device: str = "cpu", threads: int = 2
) -> tuple[Predictor, str]:
    """(predictor, backend name) for a checkpoint file (torch) or a bundle / pack folder (onnxruntime), with
    DecodeConfig overrides (``["k=3", "nms_radius_m=[2,3,5]"]``) on top of the model's own decode config."""
    from densetnt.train.config import apply_overrides
    from densetnt.train.typed import build

    if Path(path).is_file():
        import torch

        from densetnt.train.checkpoint import model_from_checkpoint

        torch.set_num_threads(threads)
        model, cfg = model_from_checkpoint(path)
        decode = build(DecodeConfig, apply_overrides(cfg.decode, decode_overrides), "decode")
        return torch_predictor(model, cfg.data, decode, device), "torch"
    predictor = Predictor.load(path, threads=threads)
    for t, spec in predictor.models.items():
        decode = build(DecodeConfig, apply_overrides(spec.decode.to_dict(), decode_overrides), "decode")
        predictor.models[t] = replace(spec, decode=decode)
    return predictor, "onnxruntime"
