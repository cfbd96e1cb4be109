"""Writing ``model.json`` (read back by :func:`densetnt_rt.model.manifest.read_manifest`) and stamping the same
identifiers into every graph's ONNX ``metadata_props``."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import onnx
import torch

from densetnt.model import DenseTNT
from densetnt.model.config import ModelConfig
from densetnt_export.config import BundleConfig
from densetnt_export.signature import GraphSignature
from densetnt_rt.atomic import atomic_write_text
from densetnt_rt.model.manifest import BUNDLE_SCHEMA, MANIFEST


def model_id(model: DenseTNT) -> str:
    """16 hex digits identifying the network: sha256 of its config and of every tensor of its state dict."""
    h = hashlib.sha256(json.dumps(model.config.to_dict(), sort_keys=True).encode())
    for name, tensor in sorted(model.state_dict().items()):
        h.update(name.encode())
        h.update(tensor.detach().to("cpu", torch.float32).contiguous().numpy().tobytes())
    return h.hexdigest()[:16]


def versions() -> dict[str, str]:
    """Versions of the packages that produced the bundle."""
    import onnxruntime
    import onnxscript

    import densetnt

    return {
        "densetnt": densetnt.__version__,
        "torch": torch.__version__,
        "onnx": onnx.__version__,
        "onnxscript": onnxscript.__version__,
        "onnxruntime": onnxruntime.__version__,
    }


def identifiers(graph: str, config: BundleConfig, mid: str, precision: str) -> dict[str, str]:
    """The ``metadata_props`` of one graph: the same identifiers as ``model.json``."""
    import densetnt

    return {
        "densetnt.schema": BUNDLE_SCHEMA,
        "densetnt.graph": graph,
        "densetnt.agent_type": config.agent_type,
        "densetnt.model_id": mid,
        "densetnt.version": densetnt.__version__,
        "densetnt.precision": precision,
    }


def stamp(proto: onnx.ModelProto, props: dict[str, str]) -> onnx.ModelProto:
    """Replace ``proto``'s metadata_props by ``props`` (in place) and return it."""
    onnx.helper.set_model_props(proto, props)
    return proto


def graph_entry(
    sig: GraphSignature,
    file: str,
    sha256: str,
    opset: int,
    exporter: str,
    fallback_reason: str | None = None,
    fused_attentions: int = 0,
) -> dict[str, Any]:
    """``graphs.<name>`` of model.json: file, sha256, opset, exporter, how many attentions run as onnxruntime's
    fused kernel (:mod:`densetnt_export.fuse_attention`) and the signature (symbolic dims as names)."""
    entry: dict[str, Any] = {
        "file": file,
        "sha256": sha256,
        "opset": opset,
        "exporter": exporter,
        "fused_attentions": fused_attentions,
        "inputs": [t.to_dict() for t in sig.inputs],
        "outputs": [t.to_dict() for t in sig.outputs],
    }
    if fallback_reason:
        entry["dynamo_failure"] = fallback_reason
    return entry


def build_manifest(
    model_config: ModelConfig,
    config: BundleConfig,
    mid: str,
    graphs: dict[str, dict[str, Any]],
    precision: str = "float32",
    parity: dict | None = None,
    source: dict | None = None,
    timings_s: dict[str, float] | None = None,
    weights: dict | None = None,
) -> dict[str, Any]:
    """The whole ``model.json`` document.

    Besides what the runtime reads (schema, agent_type, dt_s, horizons_s, future_steps, vectoriser, goals, decode,
    graphs) it records the model config, the model id, the producing versions, the measured onnxruntime-vs-torch
    differences (``parity``), where the weights came from and the
    file holding them for torch (``weights``). N per
    stage, K and the NMS radii live in ``decode`` only, so that they cannot disagree.
    """
    doc: dict[str, Any] = {
        "schema": BUNDLE_SCHEMA,
        "model_id": mid,
        "agent_type": config.agent_type,
        "precision": precision,
        "dt_s": model_config.dt_s,
        "horizons_s": list(model_config.horizons_s),
        "horizon_steps": list(model_config.horizon_steps),
        "future_steps": model_config.future_steps,
        "vectoriser": config.vectoriser.to_dict(),
        "goals": config.goals.to_dict(),
        "decode": config.decode.to_dict(),
        "model": model_config.to_dict(),
        "graphs": graphs,
        "producer": versions(),
    }
    for key, value in (
        ("parity", parity),
        ("source", source),
        ("timings_s", timings_s),
        ("weights", weights),
    ):
        if value is not None:
            doc[key] = value
    return doc


def json_safe(x: Any) -> Any:
    """``x`` with numpy scalars made plain and non-finite floats (e.g. a NaN metric) made ``None``."""
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if hasattr(x, "item") and not isinstance(x, (str, bytes)):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def write_manifest(folder: Path, doc: dict[str, Any]) -> Path:
    """Write ``doc`` as ``folder/model.json`` (atomically); returns the path."""
    path = Path(folder) / MANIFEST
    atomic_write_text(path, json.dumps(json_safe(doc), indent=2, allow_nan=False) + "\n")
    return path
