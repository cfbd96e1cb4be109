"""Fusing the exported attentions into onnxruntime's ``com.microsoft.MultiHeadAttention``.

The model writes an attention as ``softmax(q k^T) v`` over 3-D tensors (``masked_attention``: the scale is
already in q, a key mask folded into q and k as one more feature), which the exporters emit as
``MatMul(q, Transpose(k)) -> Softmax -> MatMul(., v)``. onnxruntime runs that as three kernels with the (N, Nq, Nk)
scores written to memory and read back twice. ``MultiHeadAttention`` with one head, no mask and no bias takes
onnxruntime's flash-attention kernel on the CPU instead (blocks of keys kept in cache, an online softmax): the
same result to float rounding, 0.5-0.8x the time at the goal scorer's and the global graph's shapes
(docs/decisions.md). Patterns with a bias added to the scores (a mask not folded, the floored sub-graph
attention) are left as they are: onnxruntime's kernel takes its slow, unfused path for them.

The operator is onnxruntime's own (CPU and CUDA providers); a provider without it runs that node on the CPU.
"""

from __future__ import annotations

from dataclasses import dataclass

import onnx
from onnx import helper

MS_DOMAIN = "com.microsoft"
FUSED_OP = "MultiHeadAttention"


@dataclass(frozen=True)
class _Match:
    """The four nodes of one attention and its three inputs."""

    scores: onnx.NodeProto  # MatMul(q, kt)
    softmax: onnx.NodeProto
    out: onnx.NodeProto  # MatMul(p, v)
    q: str
    k: str
    v: str


def fuse_attention(model: onnx.ModelProto) -> tuple[onnx.ModelProto, int]:
    """``model`` with every ``MatMul(q, Transpose(k)) -> Softmax(last axis) -> MatMul(., v)`` on 3-D tensors
    replaced by one ``MultiHeadAttention`` (one head, scale 1), where shape inference shows q, k and v with one
    batch size; returns (new model, number fused). The input is not changed; a graph with no such pattern comes
    back as a copy with 0."""
    out = onnx.ModelProto()
    out.CopyFrom(model)
    graph = out.graph
    matches = _matches(graph, _shapes(out))
    if not matches:
        return out, 0
    drop = {id(n) for m in matches for n in (m.scores, m.softmax, m.out)}
    first = {id(m.out): m for m in matches}
    nodes = []
    for n in graph.node:
        if id(n) in first:
            m = first[id(n)]
            nodes.append(
                helper.make_node(
                    FUSED_OP,
                    [m.q, m.k, m.v],
                    [m.out.output[0]],
                    name=f"{m.softmax.name or 'attention'}_fused",
                    domain=MS_DOMAIN,
                    num_heads=1,
                    scale=1.0,
                )
            )
        elif id(n) not in drop:
            nodes.append(n)
    del graph.node[:]
    graph.node.extend(_live(nodes, [o.name for o in graph.output]))
    if not any(o.domain == MS_DOMAIN for o in out.opset_import):
        out.opset_import.append(helper.make_opsetid(MS_DOMAIN, 1))
    return out, len(matches)


def _matches(graph: onnx.GraphProto, shapes: dict[str, tuple[int | str | None, ...]]) -> list[_Match]:
    producer = {o: n for n in graph.node for o in n.output}
    consumers: dict[str, list[onnx.NodeProto]] = {}
    for n in graph.node:
        for i in n.input:
            consumers.setdefault(i, []).append(n)
    outputs = {o.name for o in graph.output}

    def only_use(name: str) -> onnx.NodeProto | None:
        use = consumers.get(name, [])
        return use[0] if len(use) == 1 and name not in outputs else None

    found = []
    for sm in graph.node:
        if sm.op_type != "Softmax" or _axis(sm) not in (-1, 2):
            continue
        mm = producer.get(sm.input[0])
        if mm is None or mm.op_type != "MatMul" or only_use(mm.output[0]) is not sm:
            continue
        tr = producer.get(mm.input[1])
        if tr is None or tr.op_type != "Transpose" or _perm(tr) != [0, 2, 1]:
            continue
        pv = only_use(sm.output[0])
        if pv is None or pv.op_type != "MatMul" or pv.input[0] != sm.output[0]:
            continue
        q, k, v = mm.input[0], tr.input[0], pv.input[1]
        dims = [shapes.get(t) for t in (q, k, v)]
        # MultiHeadAttention takes (N, S, D) inputs of one batch N: no MatMul broadcasting over it
        if all(d is not None and len(d) == 3 for d in dims) and dims[0][0] is not None:
            if dims[0][0] == dims[1][0] == dims[2][0]:
                found.append(_Match(mm, sm, pv, q, k, v))
    return found


def _shapes(model: onnx.ModelProto) -> dict[str, tuple[int | str | None, ...]]:
    """Tensor name -> its dims from ONNX shape inference (a size, a symbol, or None when unknown); names it
    cannot place are absent."""
    g = onnx.shape_inference.infer_shapes(model).graph
    shapes = {}
    for v in list(g.value_info) + list(g.input) + list(g.output):
        t = v.type.tensor_type
        if t.HasField("shape"):
            shapes[v.name] = tuple(d.dim_param or (d.dim_value or None) for d in t.shape.dim)
    return shapes


def _live(nodes: list[onnx.NodeProto], outputs: list[str]) -> list[onnx.NodeProto]:
    """``nodes`` without those whose outputs nothing reads (the transposes of the fused keys), in order."""
    needed, keep = set(outputs), []
    for n in reversed(nodes):
        if any(o in needed for o in n.output):
            keep.append(n)
            needed.update(i for i in n.input if i)
    return keep[::-1]


def _axis(node: onnx.NodeProto) -> int:
    return next((helper.get_attribute_value(a) for a in node.attribute if a.name == "axis"), -1)


def _perm(node: onnx.NodeProto) -> list[int] | None:
    return next((list(helper.get_attribute_value(a)) for a in node.attribute if a.name == "perm"), None)
