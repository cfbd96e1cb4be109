"""Check that the three graphs export with ``torch.onnx.export(dynamo=True)`` and dynamic axes, and that
onnxruntime reproduces eager torch on the export shapes and on different ones.

``python -m densetnt.model.export_check [--hidden 128]`` prints one line per graph and exits 1 on a mismatch.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from densetnt.model.config import ModelConfig
from densetnt.model.densetnt import CompleteGraph, DenseTNT, EncodeGraph, ScoreGoalsGraph

INPUT_NAMES = {
    "encode": ["vectors", "vector_mask", "polyline_mask"],
    "score_goals": ["stage", "goals", "goal_mask", "element_features", "polyline_mask", "target_context",
                    "prefixes", "prefix_mask"],
    "complete": ["goal_sets", "element_features", "polyline_mask", "target_context"],
}


def dynamic_shapes() -> dict[str, tuple]:
    """torch.export dynamic dims per graph input: B, P, G, M, Z vary; V, F, S, C, H, T are fixed."""
    from torch.export import Dim

    b, p, g, m, z = Dim("B"), Dim("P"), Dim("G"), Dim("M"), Dim("Z")
    return {
        "encode": ({0: b, 1: p}, {0: b, 1: p}, {0: b, 1: p}),
        "score_goals": (None, {0: b, 1: g}, {0: b, 1: g}, {0: b, 1: p}, {0: b, 1: p}, {0: b}, {0: b, 1: m},
                        {0: b, 1: m}),
        "complete": ({0: b, 1: z}, {0: b, 2: p}, {0: b, 1: p}, {0: b}),
    }


def example_inputs(model: DenseTNT, b: int, p: int, g: int, m: int, z: int, stage: int, seed: int) -> dict:
    """Masked random inputs of every graph (the target polyline and at least one goal are real)."""
    gen = torch.Generator().manual_seed(seed)
    v, f = 10, model.config.num_features
    vm = torch.rand(b, p, v, generator=gen) > 0.3
    vm[:, :, 0] = True
    vm[-1, p // 2 :] = False  # the last row is padded
    vectors = torch.randn(b, p, v, f, generator=gen) * 5
    pm = vm.any(-1)
    with torch.no_grad():
        elements, context = model.encode(vectors, vm, pm)
    goals = torch.randn(b, g, 2, generator=gen) * 20
    gm = torch.rand(b, g, generator=gen) > 0.1
    gm[:, 0] = True
    prefixes = torch.randn(b, m, 2, 2, generator=gen) * 10
    return {
        "encode": (vectors, vm, pm),
        "score_goals": (torch.tensor([stage]), goals, gm, elements[:, stage], pm, context[:, stage], prefixes,
                        torch.rand(b, m, 2, generator=gen) > 0.5),
        "complete": (torch.randn(b, z, 3, 2, generator=gen) * 20, elements, pm, context),
    }


def _max_diff(session, args: tuple, ref) -> float:
    feeds = {i.name: a.numpy() for i, a in zip(session.get_inputs(), args)}
    refs = ref if isinstance(ref, tuple) else (ref,)
    return max(float(np.abs(o - r.numpy()).max()) for o, r in zip(session.run(None, feeds), refs))


def check(hidden: int = 32, tol: float = 1e-4, out_dir: Path | None = None) -> bool:
    """Export, run and compare the three graphs (files in ``out_dir``, else a temporary folder removed after)."""
    if out_dir is None:
        with tempfile.TemporaryDirectory(prefix="densetnt-export-") as tmp:
            return check(hidden, tol, Path(tmp))
    import onnxruntime as ort

    torch.manual_seed(0)
    model = DenseTNT(ModelConfig(hidden_size=hidden)).eval()
    wrappers = {"encode": EncodeGraph(model), "score_goals": ScoreGoalsGraph(model), "complete": CompleteGraph(model)}
    first = example_inputs(model, b=2, p=9, g=40, m=3, z=5, stage=1, seed=0)
    other = example_inputs(model, b=3, p=14, g=77, m=6, z=2, stage=2, seed=1)
    ok, dyn = True, dynamic_shapes()
    for name, module in wrappers.items():
        path, t0 = Path(out_dir) / f"{name}.onnx", time.perf_counter()
        torch.onnx.export(module, first[name], str(path), dynamo=True, dynamic_shapes=dyn[name],
                          input_names=INPUT_NAMES[name], optimize=True, verbose=False)
        session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        with torch.no_grad():
            diffs = [_max_diff(session, x[name], module(*x[name])) for x in (first, other)]
        ok &= max(diffs) <= tol
        print(f"{name}: exported in {time.perf_counter() - t0:.1f} s, max |ort - torch| {diffs[0]:.2e} "
              f"(export shapes), {diffs[1]:.2e} (other shapes)")
    return ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hidden", type=int, default=32)
    ap.add_argument("--tol", type=float, default=1e-4, help="max abs difference (trajectories are in metres)")
    ap.add_argument("--out", type=Path, help="keep the .onnx files in this folder")
    args = ap.parse_args(argv)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
    return 0 if check(args.hidden, args.tol, args.out) else 1


if __name__ == "__main__":
    sys.exit(main())
