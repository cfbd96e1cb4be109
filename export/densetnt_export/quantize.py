"""Dynamic int8 quantisation of the graphs (``onnxruntime.quantization.quantize_dynamic`` after its
pre-processing), and the metric change it causes on held-back scenes, measured through the runtime Predictor."""

from __future__ import annotations

import collections
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Final

import onnx

from densetnt_rt.metrics import MetricAccumulator
from densetnt_rt.predictor import Predictor
from densetnt_rt.scene import Scene

QUANTIZE_MODES: Final = ("int8",)
QUANTIZED_OPS: Final = (
    "MatMulInteger",
    "DynamicQuantizeLinear",
    "DynamicQuantizeMatMul",
    "DequantizeLinear",
    "ConvInteger",
    "QAttention",
)


def quantize_graph(src: Path, dst: Path) -> dict:
    """Write the int8 version of graph ``src`` to ``dst``: shape pre-processing (symbolic shape inference is
    skipped when it cannot handle the graph), then dynamic quantisation of the weights to signed int8.
    Returns ``{"symbolic_shape_inference": bool, "quantized_nodes": {op: count}}``."""
    from onnxruntime.quantization import QuantType, quantize_dynamic
    from onnxruntime.quantization.shape_inference import quant_pre_process

    with tempfile.TemporaryDirectory(prefix="densetnt-quant-") as tmp:
        pre = Path(tmp) / "pre.onnx"
        symbolic = True
        try:
            quant_pre_process(str(src), str(pre))
        except Exception:  # noqa: BLE001 - its symbolic shape inference does not know every op; retry without it
            symbolic = False
            quant_pre_process(str(src), str(pre), skip_symbolic_shape=True)
        quantize_dynamic(str(pre), str(dst), weight_type=QuantType.QInt8)
    ops = collections.Counter(n.op_type for n in onnx.load(str(dst)).graph.node)
    return {"symbolic_shape_inference": symbolic, "quantized_nodes": {k: ops[k] for k in QUANTIZED_OPS if ops[k]}}


def holdout_metrics(
    predictor: Predictor, scenes: Iterable[Scene], agent_type: str, future_steps: int, dt_s: float
) -> tuple[dict[str, float], int]:
    """Waymo metrics (minADE, minFDE, MR, mAP per horizon and their means) of ``predictor`` on the targets of
    ``agent_type`` with ground truth in ``scenes``, as ``densetnt eval`` computes them; and the target count."""
    from densetnt_rt.evaluation import add_scene

    acc = MetricAccumulator()
    n = sum(add_scene(acc, predictor, s, agent_type, future_steps, dt_s) for s in scenes)
    return acc.compute().get(agent_type, {}), n


def metric_change(fp32: dict[str, float], int8: dict[str, float]) -> dict[str, dict[str, float]]:
    """``{metric: {"float32": a, "int8": b, "delta": b - a}}`` for every metric of both rows."""
    return {k: {"float32": fp32[k], "int8": int8[k], "delta": int8[k] - fp32[k]} for k in sorted(fp32.keys() & int8)}


def quantization_record(
    fp32_bundle: Path,
    int8_bundle: Path,
    scenes: list[Scene],
    agent_type: str,
    future_steps: int,
    dt_s: float,
    graphs: dict[str, dict],
) -> dict:
    """The ``quantization`` section of model.json: method, per-graph info and the held-back metric change."""
    fp32_row, n = holdout_metrics(Predictor.load(fp32_bundle), scenes, agent_type, future_steps, dt_s)
    if n == 0:
        raise ValueError(
            f"the {len(scenes)} held-back scenes have no {agent_type} target with ground truth: "
            "int8 quantisation needs them to measure its metric change"
        )
    int8_row, _ = holdout_metrics(Predictor.load(int8_bundle), scenes, agent_type, future_steps, dt_s)
    return {
        "mode": "int8",
        "method": "onnxruntime.quantization.quantize_dynamic (QInt8 weights) after quant_pre_process",
        "graphs": graphs,
        "holdout": {"scenes": len(scenes), "targets": n, "agent_type": agent_type},
        "metrics": metric_change(fp32_row, int8_row),
    }
