"""Does int8 pay on this CPU? Each graph of a bundle in float32, dynamic int8 and static QDQ int8, timed on the
inputs the runtime really feeds it.

    python benchmarks/int8_static.py [--bundle DIR] [--scenes 20] [--out benchmarks/results/int8]

The graph inputs are recorded while the runtime predicts synthetic validation scenes (seeds from VAL_SEED) with
the bundle (default: the shipped vehicle bundle). Static quantisation (onnxruntime.quantization.quantize_static,
QDQ format, per-channel int8 weights, uint8 activations, MinMax calibration) calibrates on the even-numbered
calls and is timed and compared on the odd ones; dynamic quantisation (quantize_dynamic, int8 weights) is timed on
the same calls. Reports per graph the median time of a call (ms) in each precision, the speed-up and the largest
output difference against float32; writes int8.md and int8.json.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT  # noqa: E402

from densetnt.synth import VAL_SEED, generate_scene  # noqa: E402
from densetnt_rt.model.pack import DEFAULT_PACK  # noqa: E402
from densetnt_rt.predictor import Predictor  # noqa: E402

DEFAULT_BUNDLE = DEFAULT_PACK / "vehicle"


def record_feeds(bundle: Path, scenes: int) -> dict[str, list[dict[str, np.ndarray]]]:
    """{graph: [input feed of one call]} while the runtime predicts ``scenes`` synthetic validation scenes."""
    pred = Predictor.load(bundle)
    backend = next(iter(pred.models.values())).backend
    feeds: dict[str, list[dict[str, np.ndarray]]] = collections.defaultdict(list)
    run = backend._run

    def recording(graph: str, *arrays: np.ndarray) -> list[np.ndarray]:
        feeds[graph].append(dict(zip(backend._names[graph], [np.array(a) for a in arrays], strict=True)))
        return run(graph, *arrays)

    backend._run = recording
    agent = next(iter(pred.models))
    for k in range(scenes):
        pred.predict(generate_scene(VAL_SEED + k, target_type=agent))
    return feeds


def quantized(src: Path, tmp: Path, calib: list[dict[str, np.ndarray]]) -> dict[str, Path]:
    """{"dynamic int8": path, "static QDQ int8": path} of graph ``src``."""
    from onnxruntime.quantization import (
        CalibrationDataReader,
        CalibrationMethod,
        QuantFormat,
        QuantType,
        quantize_dynamic,
        quantize_static,
    )
    from onnxruntime.quantization.shape_inference import quant_pre_process

    class Reader(CalibrationDataReader):
        def __init__(self) -> None:
            self.it = iter(calib)

        def get_next(self):
            return next(self.it, None)

    pre = tmp / f"{src.stem}.pre.onnx"
    try:
        quant_pre_process(str(src), str(pre))
    except Exception:  # noqa: BLE001 - its symbolic shape inference does not know every op; retry without it
        quant_pre_process(str(src), str(pre), skip_symbolic_shape=True)
    out = {"dynamic int8": tmp / f"{src.stem}.dyn.onnx", "static QDQ int8": tmp / f"{src.stem}.qdq.onnx"}
    quantize_dynamic(str(pre), str(out["dynamic int8"]), weight_type=QuantType.QInt8)
    quantize_static(
        str(pre),
        str(out["static QDQ int8"]),
        Reader(),
        quant_format=QuantFormat.QDQ,
        per_channel=True,
        weight_type=QuantType.QInt8,
        activation_type=QuantType.QUInt8,
        calibrate_method=CalibrationMethod.MinMax,
    )
    return out


def time_graph(path: Path, calls: list[dict[str, np.ndarray]], repeats: int) -> tuple[float, list]:
    """(median ms of one call, outputs of each call) on two threads, as the runtime runs its sessions."""
    import onnxruntime as ort

    from densetnt_rt.model.ort_backend import session_options

    sess = ort.InferenceSession(str(path), session_options(2), providers=["CPUExecutionProvider"])
    outs = [sess.run(None, fd) for fd in calls]
    times = []
    for _ in range(repeats):
        for fd in calls:
            t = time.perf_counter()
            sess.run(None, fd)
            times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e3, outs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bundle", type=Path, default=DEFAULT_BUNDLE)
    ap.add_argument("--scenes", type=int, default=20, help="synthetic validation scenes whose calls are recorded")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "int8")
    args = ap.parse_args(argv)
    feeds = record_feeds(args.bundle, args.scenes)
    rows = []
    with tempfile.TemporaryDirectory(prefix="densetnt-int8-") as tmp:
        for graph, calls in feeds.items():
            calib, test = calls[::2], calls[1::2]
            src = args.bundle / f"{graph}.onnx"
            base_ms, base_out = time_graph(src, test, args.repeats)
            rows.append(
                {
                    "graph": graph,
                    "precision": "float32",
                    "ms": base_ms,
                    "speedup": 1.0,
                    "max_abs_diff": 0.0,
                    "calls": len(test),
                }
            )
            for name, path in quantized(src, Path(tmp), calib).items():
                ms, out = time_graph(path, test, args.repeats)
                diff = max(float(np.max(np.abs(a - b))) for o, r in zip(out, base_out) for a, b in zip(o, r))
                rows.append(
                    {
                        "graph": graph,
                        "precision": name,
                        "ms": ms,
                        "speedup": base_ms / ms,
                        "max_abs_diff": diff,
                        "calls": len(test),
                    }
                )
                print(
                    f"{graph} {name}: {ms:.2f} ms against {base_ms:.2f} (x{base_ms / ms:.2f}), max |diff| {diff:.3g}",
                    flush=True,
                )
    model_id = json.loads((args.bundle / "model.json").read_text())["model_id"]
    text = [
        "# int8 on this CPU",
        "",
        f"`python benchmarks/int8_static.py` on {args.bundle.name} bundle {model_id} "
        f"({args.scenes} synthetic validation scenes; median ms of one graph call, 2 threads)",
        "",
        "| graph | precision | ms | speed-up | max abs diff vs float32 | calls |",
        "|---|---|---|---|---|---|",
    ]
    text += [
        f"| {r['graph']} | {r['precision']} | {r['ms']:.2f} | {r['speedup']:.2f}x | {r['max_abs_diff']:.3g} | "
        f"{r['calls']} |"
        for r in rows
    ]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "int8.md").write_text("\n".join(text) + "\n")
    (args.out / "int8.json").write_text(
        json.dumps({"bundle": args.bundle.name, "model_id": model_id, "scenes": args.scenes, "rows": rows}, indent=1)
    )
    print("\n".join(text))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
