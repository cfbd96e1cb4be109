"""Fusing exported attentions into onnxruntime's MultiHeadAttention: which patterns, same results, recorded."""

from __future__ import annotations

import json

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch
from torch import nn

from densetnt.model.attention import masked_attention
from densetnt_export.fuse_attention import FUSED_OP, MS_DOMAIN, fuse_attention
from densetnt_rt.model.manifest import GRAPHS


class _Attention(nn.Module):
    """masked_attention over (N, Nq, D) queries and (N, Nk, D) keys / values, the mask folded or as a bias."""

    def __init__(self, fold_mask: bool) -> None:
        super().__init__()
        self.fold_mask = fold_mask

    def forward(self, q, k, v, key_mask):
        return masked_attention(q, k, v, key_mask, fold_mask=self.fold_mask) * 2.0


def _export(fold_mask: bool) -> onnx.ModelProto:
    args = _inputs(np.random.default_rng(0), 3, 7, 11)
    dims = {"n": torch.export.Dim("n", min=1), "q": torch.export.Dim("q", min=1), "k": torch.export.Dim("k", min=1)}
    shapes = {"q": {0: dims["n"], 1: dims["q"]}, "k": {0: dims["n"], 1: dims["k"]}, "v": {0: dims["n"], 1: dims["k"]}}
    shapes["key_mask"] = {0: dims["n"], 1: dims["k"]}
    program = torch.onnx.export(
        _Attention(fold_mask),
        tuple(torch.from_numpy(a) for a in args.values()),
        dynamo=True,
        input_names=list(args),
        output_names=["y"],
        dynamic_shapes=shapes,
        optimize=True,
        verbose=False,
    )
    return program.model_proto


def _inputs(rng: np.random.Generator, n: int, nq: int, nk: int) -> dict[str, np.ndarray]:
    mask = rng.random((n, nk)) < 0.7
    mask[-1] = True
    if n > 1:
        mask[0] = False  # a row with no real key: zero out
    return {
        "q": rng.standard_normal((n, nq, 8)).astype(np.float32),
        "k": rng.standard_normal((n, nk, 8)).astype(np.float32),
        "v": rng.standard_normal((n, nk, 8)).astype(np.float32),
        "key_mask": mask,
    }


def _run(model: onnx.ModelProto, feed: dict[str, np.ndarray]) -> np.ndarray:
    sess = ort.InferenceSession(model.SerializeToString(), providers=["CPUExecutionProvider"])
    return sess.run(None, feed)[0]


@pytest.fixture(scope="module")
def folded() -> onnx.ModelProto:
    return _export(fold_mask=True)


def test_a_folded_mask_attention_becomes_one_fused_node_with_the_same_results(folded):
    fused, count = fuse_attention(folded)
    onnx.checker.check_model(fused, full_check=True)
    ops = [n.op_type for n in fused.graph.node]
    assert count == 1 and ops.count(FUSED_OP) == 1 and "Softmax" not in ops
    assert any(o.domain == MS_DOMAIN for o in fused.opset_import)
    assert [n.op_type for n in folded.graph.node].count("Softmax") == 1, "the input model is left as it was"
    for n, nq, nk in ((3, 7, 11), (1, 40, 300), (5, 1, 2)):
        feed = _inputs(np.random.default_rng(n), n, nq, nk)
        want = _attention_numpy(feed) * 2.0
        np.testing.assert_allclose(_run(folded, feed), want, atol=1e-5)
        np.testing.assert_allclose(_run(fused, feed), want, atol=1e-5)


def test_an_attention_with_its_mask_as_a_bias_on_the_scores_is_left_alone():
    model = _export(fold_mask=False)
    fused, count = fuse_attention(model)
    assert count == 0 and FUSED_OP not in [n.op_type for n in fused.graph.node]
    assert not any(o.domain == MS_DOMAIN for o in fused.opset_import)


def test_scores_read_by_anything_else_are_not_fused(folded):
    model = onnx.ModelProto()
    model.CopyFrom(folded)
    softmax = next(n for n in model.graph.node if n.op_type == "Softmax")
    probs = onnx.helper.make_tensor_value_info(softmax.output[0], onnx.TensorProto.FLOAT, None)
    model.graph.output.append(probs)  # the probabilities are now a graph output as well
    assert fuse_attention(model)[1] == 0


def test_keys_broadcast_over_the_query_batch_are_not_fused():
    """MatMul broadcasts a batch of 1 over q's; MultiHeadAttention would not, so such a pattern stays as it is."""
    h = onnx.helper
    f = onnx.TensorProto.FLOAT
    graph = h.make_graph(
        [
            h.make_node("Transpose", ["k"], ["kt"], perm=[0, 2, 1]),
            h.make_node("MatMul", ["q", "kt"], ["s"]),
            h.make_node("Softmax", ["s"], ["p"], axis=-1),
            h.make_node("MatMul", ["p", "v"], ["y"]),
        ],
        "g",
        [
            h.make_tensor_value_info("q", f, ["n", "nq", 8]),
            h.make_tensor_value_info("k", f, [1, "nk", 8]),
            h.make_tensor_value_info("v", f, [1, "nk", 8]),
        ],
        [h.make_tensor_value_info("y", f, None)],
    )
    model = h.make_model(graph, opset_imports=[h.make_opsetid("", 18)])
    assert fuse_attention(model)[1] == 0
    same = h.make_graph(
        graph.node,
        "g",
        [h.make_tensor_value_info(n, f, ["n", s, 8]) for n, s in (("q", "nq"), ("k", "nk"), ("v", "nk"))],
        [h.make_tensor_value_info("y", f, None)],
    )
    assert fuse_attention(h.make_model(same, opset_imports=[h.make_opsetid("", 18)]))[1] == 1


def test_bundles_record_their_fused_attentions_and_can_go_without(bundle, tmp_path, model):
    from densetnt_export.bundle import export_bundle
    from densetnt_export.config import BundleConfig

    doc = json.loads((bundle / "model.json").read_text())
    counts = {name: doc["graphs"][name]["fused_attentions"] for name in GRAPHS}
    assert counts == {"encoder": 1, "goal_scorer": 1, "completer": 0}, "global graph, goal-to-map attention"
    for name, count in counts.items():
        ops = [n.op_type for n in onnx.load(str(bundle / f"{name}.onnx")).graph.node]
        assert ops.count(FUSED_OP) == count
    plain = export_bundle(model, BundleConfig(agent_type="vehicle"), tmp_path / "plain", fuse_attentions=False)
    assert all(g["fused_attentions"] == 0 for g in plain.manifest["graphs"].values())


def _attention_numpy(feed: dict[str, np.ndarray]) -> np.ndarray:
    """softmax(q k^T / sqrt(d)) v over the real keys; a row with no real key is zero."""
    q, k, v, mask = feed["q"], feed["k"], feed["v"], feed["key_mask"]
    s = np.einsum("nqd,nkd->nqk", q, k) / np.sqrt(q.shape[-1])
    s = np.where(mask[:, None, :], s, -np.inf)
    with np.errstate(invalid="ignore"):
        p = np.exp(s - s.max(-1, keepdims=True))
        p = p / p.sum(-1, keepdims=True)
    out = np.einsum("nqk,nkd->nqd", np.nan_to_num(p), v)
    return (out * mask.any(-1)[:, None, None]).astype(np.float32)
