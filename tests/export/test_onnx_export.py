"""The exporter's signature check and its TorchScript fallback (on a small module with the encoder's signature,
since the TorchScript exporter cannot trace the model's LayerNorm over ``x.shape[-1:]``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import onnxruntime as ort
import pytest
import torch
from torch import nn

from densetnt.model import ModelConfig
from densetnt_export.inputs import PARITY_SIZES, synthetic_inputs
from densetnt_export.onnx_export import ExportError, check_signature, default_workers, export_graph, export_graphs
from densetnt_export.signature import graph_signatures


class MaskedMeanEncoder(nn.Module):
    """The encoder's signature: a Linear over the vectors, masked mean over V, copied to the S branches."""

    def __init__(self, features: int, hidden: int) -> None:
        super().__init__()
        self.lin = nn.Linear(features, hidden)

    def forward(self, vectors: torch.Tensor, vector_mask: torch.Tensor, polyline_mask: torch.Tensor):
        m = (vector_mask & polyline_mask.unsqueeze(-1)).unsqueeze(-1).float()  # (B, P, V, 1)
        x = (self.lin(vectors) * m).sum(2) / m.sum(2).clamp(min=1.0)  # (B, P, H)
        feats = x.unsqueeze(1).repeat(1, 3, 1, 1)  # (B, S, P, H)
        return feats, feats[:, :, 0]


@pytest.fixture(scope="module")
def sig():
    return graph_signatures(ModelConfig(hidden_size=16))["encoder"]


@pytest.mark.parametrize("exporter", ["torchscript", "dynamo"])
def test_both_exporters_give_the_contract_signature_and_dynamic_axes(exporter, sig):
    torch.manual_seed(0)
    module = MaskedMeanEncoder(30, 16).eval()
    e = export_graph(module, sig, exporter=exporter)
    assert e.exporter == exporter and e.fallback_reason is None
    sess = ort.InferenceSession(e.model.SerializeToString(), providers=["CPUExecutionProvider"])
    for sizes in PARITY_SIZES:
        x = synthetic_inputs(sig, sizes, np.random.default_rng(1))
        got = sess.run(None, x)
        with torch.no_grad():
            ref = module(*(torch.from_numpy(v) for v in x.values()))
        assert max(float(np.abs(g - r.numpy()).max()) for g, r in zip(got, ref)) < 1e-5


def test_auto_falls_back_to_torchscript_and_records_why(sig, monkeypatch):
    import densetnt_export.onnx_export as oe

    def no_dynamo(*args, **kwargs):
        raise RuntimeError("dynamo is unavailable")

    monkeypatch.setattr(oe, "_dynamo", no_dynamo)
    e = export_graph(MaskedMeanEncoder(30, 16), sig, exporter="auto")
    assert e.exporter == "torchscript" and e.fallback_reason == "RuntimeError: dynamo is unavailable"
    with pytest.raises(ExportError, match="dynamo export failed"):
        export_graph(MaskedMeanEncoder(30, 16), sig, exporter="dynamo")


def test_a_graph_with_other_names_or_fixed_axes_fails_the_signature_check(sig, bundle):
    import onnx

    proto = onnx.load(str(bundle / "encoder.onnx"))
    check_signature(proto, sig)
    proto.graph.input[0].type.tensor_type.shape.dim[1].dim_value = 7  # P fixed at 7
    with pytest.raises(ExportError, match="inputs"):
        check_signature(proto, sig)
    proto = onnx.load(str(bundle / "encoder.onnx"))
    proto.graph.output[1].name = "context"
    with pytest.raises(ExportError, match="outputs"):
        check_signature(proto, sig)


class Broken(MaskedMeanEncoder):
    def forward(self, vectors, vector_mask, polyline_mask):
        raise RuntimeError("this graph cannot be traced")


def test_graphs_exported_in_worker_processes_are_those_exported_here(sig):
    torch.manual_seed(0)
    names = ("first", "second", "third")
    sigs = {n: replace(sig, name=n) for n in names}
    modules = {n: MaskedMeanEncoder(30, 16).eval() for n in names}
    finished: list[str] = []
    pooled = export_graphs(modules, sigs, exporter="dynamo", workers=2, done=lambda e: finished.append(e.name))
    here = export_graphs(modules, sigs, exporter="dynamo", workers=1)
    assert list(pooled) == list(here) == list(names) and sorted(finished) == sorted(names)
    for n in names:
        assert pooled[n].name == n and pooled[n].exporter == "dynamo"
        assert pooled[n].model.SerializeToString() == here[n].model.SerializeToString()


def test_a_worker_process_failure_names_its_graph(sig):
    sigs = {n: replace(sig, name=n) for n in ("fine", "broken")}
    modules = {"fine": MaskedMeanEncoder(30, 16), "broken": Broken(30, 16)}
    with pytest.raises(ExportError, match="(?s)broken: dynamo export failed: .*cannot be traced"):
        export_graphs(modules, sigs, exporter="dynamo", workers=2)


def test_default_workers_are_bounded_by_graphs_and_cores(monkeypatch):
    import multiprocessing

    import densetnt_export.onnx_export as oe

    monkeypatch.setattr(oe.os, "sched_getaffinity", lambda _: set(range(16)), raising=False)
    assert (default_workers(1), default_workers(3), default_workers(8)) == (1, 3, 4)
    monkeypatch.setattr(oe.os, "sched_getaffinity", lambda _: {0, 1}, raising=False)
    assert default_workers(8) == 2
    monkeypatch.setattr(multiprocessing.current_process(), "_config", {"daemon": True})
    assert default_workers(8) == 1
