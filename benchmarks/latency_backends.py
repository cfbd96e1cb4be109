"""The models benchmarks/latency.py times: the shipped pack as deployed or one model for every target, on
onnxruntime and on eager torch with the same weights (:func:`build_backends`), and the FLOPs of each graph call of
one prediction (:func:`graph_flops`)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from latency_cases import Case

from densetnt_rt.model.manifest import MANIFEST
from densetnt_rt.model.pack import DEFAULT_PACK

PACK_MODEL = DEFAULT_PACK / "vehicle" / MANIFEST


def build_backends(
    work: Path,
    checkpoint: Path | None,
    bundle: Path | None,
    smoke: bool,
    decode_sets: list[str] = (),
    pack: Path | None = None,
) -> tuple[dict, dict, Path]:
    """{name: Predictor} for onnxruntime and eager torch with the same weights, {agent type: torch model} and the
    path `densetnt-rt predict --model` reads. Without ``checkpoint`` or ``bundle`` (and not ``smoke``): the
    shipped pack, each target on its type's bundle (:func:`pack_backends`). Otherwise one model for every
    target: ``checkpoint`` (a vehicle training checkpoint), ``bundle`` (a bundle folder with weights.npz) or,
    with ``smoke``, seeded random weights in a tiny version of the pack's vehicle architecture, exported here so
    that torch and onnxruntime run identical weights; ``pack``: another pack than the shipped one, as deployed.
    Decoded with the source's decode section plus ``decode_sets``."""
    import torch

    from densetnt.model import DenseTNT, ModelConfig
    from densetnt.train.checkpoint import model_from_checkpoint
    from densetnt.train.config import DataConfig
    from densetnt.train.evaluation import torch_predictor
    from densetnt_export.bundle import export_bundle
    from densetnt_export.config import BundleConfig
    from densetnt_export.weights import model_from_bundle
    from densetnt_rt.model.manifest import read_manifest
    from densetnt_rt.predictor import Predictor

    if checkpoint is None and bundle is None and not smoke:
        return pack_backends(work, pack or DEFAULT_PACK, decode_sets)
    if checkpoint is not None:
        model, cfg = model_from_checkpoint(checkpoint)
        bcfg = BundleConfig.from_train_config(cfg, list(decode_sets))
    else:
        pack = read_manifest((bundle or PACK_MODEL.parent) / MANIFEST)
        if smoke:
            torch.manual_seed(0)
            model = DenseTNT(ModelConfig.from_dict(dict(pack.raw["model"], hidden_size=16, subgraph_depth=1)))
        else:
            model = model_from_bundle(pack.folder)
        bcfg = BundleConfig.from_manifest(pack, list(decode_sets))
    model.eval()
    bundles = {"onnxruntime": export_bundle(model, bcfg, work / "fp32", overwrite=True).path}
    predictors = {name: Predictor.load(path, threads=2) for name, path in bundles.items()}
    data = DataConfig(agent_type="vehicle", vectoriser=bcfg.vectoriser, goals=bcfg.goals)
    # the same pipeline: targets side by side on 2 threads, as the onnxruntime predictor runs them
    predictors["torch eager"] = torch_predictor(model, data, bcfg.decode, target_threads=2)
    save_torch_models(work, {"vehicle": model})
    return predictors, {"vehicle": model}, bundles["onnxruntime"]


def pack_backends(work: Path, pack: Path, decode_sets: list[str] = ()) -> tuple[dict, dict, Path]:
    """:func:`build_backends` for a pack as shipped: onnxruntime loads its graphs, eager torch its bundles'
    weights.npz (the weights the graphs were exported from and parity-checked against, `model.json` "parity"),
    each agent type with its own bundle's vectoriser, goal and decode settings (plus ``decode_sets``)."""
    from densetnt.train.config import DataConfig
    from densetnt.train.evaluation import torch_spec
    from densetnt_export.config import BundleConfig
    from densetnt_export.weights import model_from_bundle
    from densetnt_rt.model.manifest import read_manifest
    from densetnt_rt.predictor import Predictor

    ort = Predictor.load(pack, threads=2)
    models, specs = {}, {}
    for agent, spec in ort.models.items():
        m = read_manifest(pack / agent / MANIFEST)
        bcfg = BundleConfig.from_manifest(m, list(decode_sets))
        models[agent] = model_from_bundle(m.folder).eval()
        ort.models[agent] = replace(spec, decode=bcfg.decode)
        data = DataConfig(agent_type=agent, vectoriser=bcfg.vectoriser, goals=bcfg.goals)
        specs[agent] = torch_spec(models[agent], data, bcfg.decode)
    save_torch_models(work, models)
    return {"onnxruntime": ort, "torch eager": Predictor(specs, target_threads=ort.target_threads)}, models, pack


def models_line(path: Path, models: dict, smoke: bool) -> str:
    """What the run measured, in one line of the report."""
    if smoke:
        return "seeded random weights, a tiny version of the pack's vehicle architecture, for every target"
    if len(models) > 1:
        return f"the pack {path} as deployed: " + ", ".join(f"{a} targets on its {a} bundle" for a in models)
    return f"one model for every target: {path}"


def save_torch_models(work: Path, models: dict) -> None:
    """work/torch_model.pt: {agent type: {"model": config, "state_dict": ...}} for the torch cold start."""
    import torch

    doc = {a: {"model": m.config.to_dict(), "state_dict": m.state_dict()} for a, m in models.items()}
    torch.save(doc, work / "torch_model.pt")


def graph_flops(models: dict, predictor, case: Case) -> tuple[dict[str, float], dict[str, int]]:
    """FLOPs of each graph call of one prediction, counted by torch from the shapes of the calls made and summed
    into the stages the timer names (the shared goal context's graphs into their stage's scorer, the map and
    agent encoders into the encoder), over every model of the predictor (``models``: its torch models by agent
    type); and the shapes of the first vehicle target: polylines P, vectors per polyline V and candidates scored
    at 8 s G."""
    from torch.utils.flop_counter import FlopCounterMode

    from densetnt.model.torch_backend import TorchBackend

    counts: dict[str, float] = {}
    shapes: dict[str, int] = {}

    def scorer(stage) -> str:
        return f"scorer {(3, 5, 8)[int(stage[0])]}s"

    class Counting(TorchBackend):
        def __init__(self, model, agent: str) -> None:
            super().__init__(model)
            self.agent = agent

        def _count(self, name, fn, *args):
            with FlopCounterMode(display=False) as fc:
                out = fn(*args)
            counts[name] = counts.get(name, 0.0) + fc.get_total_flops()
            return out

        def _shape(self, key: str, value: int) -> None:
            if self.agent == "vehicle":
                shapes.setdefault(key, value)

        def encode(self, *a):
            self._shape("P", int(a[0].shape[1]))
            self._shape("V", int(a[0].shape[2]))
            return self._count("encoder", super().encode, *a)

        def encode_map(self, *a):
            return self._count("encoder", super().encode_map, *a)

        def encode_agents(self, *a):
            return self._count("encoder", super().encode_agents, *a)

        def score_goals(self, stage, *a):
            if int(stage[0]) == 2:
                self._shape("G", int(a[0].shape[1]))
            return self._count(scorer(stage), super().score_goals, stage, *a)

        def context_keys(self, stage, *a):
            return self._count(scorer(stage), super().context_keys, stage, *a)

        def goal_context(self, stage, *a):
            return self._count(scorer(stage), super().goal_context, stage, *a)

        def score_context(self, stage, *a):
            if int(stage[0]) == 2:
                self._shape("G", int(a[0].shape[1]))
            return self._count(scorer(stage), super().score_context, stage, *a)

        def complete(self, *a):
            return self._count("completer", super().complete, *a)

    specs = dict(predictor.models)
    for agent, spec in specs.items():
        predictor.models[agent] = replace(spec, backend=Counting(models[agent], agent))
    try:
        predictor.predict(case.scene)
    finally:
        predictor.models.update(specs)
    return counts, shapes
