"""Exporting one wrapper module to an ONNX ``ModelProto`` with named inputs/outputs and dynamic axes.

The dynamo exporter (``torch.onnx.export(..., dynamo=True)`` with ``torch.export.Dim`` dynamic shapes) is the
default; ``exporter="auto"`` falls back to the TorchScript exporter (``dynamo=False`` with ``dynamic_axes``)
when dynamo fails or yields a graph whose signature is not the contract's, and records why.

A bundle's graphs are independent, and the dynamo exporter spends ~10-25 s per graph tracing in Python on one
core, so :func:`export_graphs` exports them in that many processes at a time (``workers``).
"""

from __future__ import annotations

import contextlib
import io
import logging
import multiprocessing
import os
import time
import warnings
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Final

import numpy as np
import onnx
import torch
from torch import nn

from densetnt_export.inputs import EXPORT_SIZES, synthetic_inputs
from densetnt_export.signature import GraphSignature

OPSET: Final = 18
EXPORTERS: Final = ("auto", "dynamo", "torchscript")
_ONNX_DTYPES: Final = {
    "float32": onnx.TensorProto.FLOAT,
    "bool": onnx.TensorProto.BOOL,
    "int64": onnx.TensorProto.INT64,
}


class ExportError(RuntimeError):
    """A graph could not be exported with the contract's signature."""


@dataclass(frozen=True)
class ExportedGraph:
    """model: the ONNX graph; exporter: "dynamo" or "torchscript"; fallback_reason: why dynamo was not used."""

    name: str
    model: onnx.ModelProto
    exporter: str
    seconds: float
    fallback_reason: str | None = None


def example_args(sig: GraphSignature) -> tuple[torch.Tensor, ...]:
    """Tracing inputs at :data:`EXPORT_SIZES` (stage 1, so that prefix slot 0 is in use)."""
    arrays = synthetic_inputs(sig, EXPORT_SIZES, np.random.default_rng(0), stage=1)
    return tuple(torch.from_numpy(arrays[name]) for name in sig.input_names)


def export_graph(module: nn.Module, sig: GraphSignature, opset: int = OPSET, exporter: str = "auto") -> ExportedGraph:
    """Export ``module`` (a wrapper of :mod:`densetnt_export.wrappers`) with signature ``sig``."""
    if exporter not in EXPORTERS:
        raise ValueError(f"exporter must be one of {EXPORTERS}, got {exporter!r}")
    module.eval()
    args = example_args(sig)
    start = time.perf_counter()
    reason = None
    if exporter in ("auto", "dynamo"):
        try:
            proto = _dynamo(module, sig, args, opset)
            check_signature(proto, sig)
            return ExportedGraph(sig.name, proto, "dynamo", time.perf_counter() - start)
        except Exception as e:  # noqa: BLE001 - any dynamo failure is reported or triggers the fallback
            if exporter == "dynamo":
                raise ExportError(f"{sig.name}: dynamo export failed: {type(e).__name__}: {e}") from e
            reason = _first_line(e)
    try:
        proto = _torchscript(module, sig, args, opset)
    except Exception as e:  # noqa: BLE001 - the TorchScript exporter raises many types
        before = f" (after dynamo failed: {reason})" if reason else ""
        raise ExportError(f"{sig.name}: TorchScript export failed: {_first_line(e)}{before}") from e
    check_signature(proto, sig)
    return ExportedGraph(sig.name, proto, "torchscript", time.perf_counter() - start, reason)


def default_workers(graphs: int) -> int:
    """Processes :func:`export_graphs` uses by default: one per usable core, at most 4 and at most ``graphs``;
    1 inside a daemonic process (which may not start children)."""
    if multiprocessing.current_process().daemon:
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(cores, 4, graphs))


def export_graphs(
    modules: dict[str, nn.Module],
    sigs: dict[str, GraphSignature],
    opset: int = OPSET,
    exporter: str = "auto",
    workers: int | None = None,
    done: Callable[[ExportedGraph], None] = lambda _: None,
) -> dict[str, ExportedGraph]:
    """:func:`export_graph` for every graph of ``sigs`` (returned in its order), ``workers`` at a time in fresh
    ("spawn") processes (default :func:`default_workers`; 1: in this process), calling ``done`` as each one is
    finished. The graphs are those of exporting them one by one here: the same tracing inputs and exporter."""
    names = list(sigs)
    n = default_workers(len(names)) if workers is None else max(1, min(workers, len(names)))
    if n == 1:
        out = {}
        for name in names:
            out[name] = export_graph(modules[name], sigs[name], opset, exporter)
            done(out[name])
        return out
    with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn")) as pool:
        jobs = [pool.submit(export_graph, modules[name], sigs[name], opset, exporter) for name in names]
        try:
            for job in as_completed(jobs):
                done(job.result())
        except BrokenProcessPool as e:  # a worker died (killed, out of memory): say so, not a pickling trace
            raise ExportError(f"an export worker process died ({e}); retry with one worker") from e
        finally:  # after a failure, the graphs not started yet are not exported
            for job in jobs:
                job.cancel()
        return {name: job.result() for name, job in zip(names, jobs)}


def _dynamo(module: nn.Module, sig: GraphSignature, args: tuple[torch.Tensor, ...], opset: int) -> onnx.ModelProto:
    dims = {d: torch.export.Dim(d, min=1) for d in sig.dynamic_dims}
    shapes = {t.name: {i: dims[d] for i, d in enumerate(t.shape) if isinstance(d, str)} or None for t in sig.inputs}
    with _quiet():
        program = torch.onnx.export(
            module,
            args,
            dynamo=True,
            input_names=sig.input_names,
            output_names=sig.output_names,
            opset_version=opset,
            dynamic_shapes=shapes,
            optimize=True,
            verbose=False,
        )
    return program.model_proto


def _torchscript(module: nn.Module, sig: GraphSignature, args: tuple[torch.Tensor, ...], opset: int) -> onnx.ModelProto:
    axes = {t.name: {i: d for i, d in enumerate(t.shape) if isinstance(d, str)} for t in sig.inputs + sig.outputs}
    buf = io.BytesIO()
    with _quiet():
        torch.onnx.export(
            module,
            args,
            buf,
            dynamo=False,
            input_names=sig.input_names,
            output_names=sig.output_names,
            opset_version=opset,
            dynamic_axes={k: v for k, v in axes.items() if v},
            do_constant_folding=True,
        )
    return onnx.load_from_string(buf.getvalue())


def check_signature(proto: onnx.ModelProto, sig: GraphSignature) -> None:
    """Raise :class:`ExportError` unless the graph's inputs/outputs have the contract's names, dtypes and dims
    (symbolic dims must carry the contract's names, fixed dims its sizes)."""
    for kind, got, want in (("inputs", proto.graph.input, sig.inputs), ("outputs", proto.graph.output, sig.outputs)):
        got_sig = [(v.name, v.type.tensor_type.elem_type, _dims(v)) for v in got]
        want_sig = [(t.name, _ONNX_DTYPES[t.dtype], tuple(t.shape)) for t in want]
        if got_sig != want_sig:
            raise ExportError(f"{sig.name}: exported {kind} {got_sig} differ from the contract {want_sig}")


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return f"{type(e).__name__}: {text.splitlines()[0]}" if text else type(e).__name__


def _dims(value: onnx.ValueInfoProto) -> tuple[int | str, ...]:
    return tuple(d.dim_param if d.HasField("dim_param") else d.dim_value for d in value.type.tensor_type.shape.dim)


@contextlib.contextmanager
def _quiet():
    """Silence the exporters' progress prints and deprecation warnings (errors still propagate)."""
    log = logging.getLogger("torch.onnx")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            yield
    finally:
        log.setLevel(level)
