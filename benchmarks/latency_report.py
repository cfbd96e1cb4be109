"""Markdown tables and the latency-against-map-size picture of benchmarks/latency.py."""

from __future__ import annotations

from pathlib import Path

ORT = "onnxruntime"
TORCH = "torch eager"


def render(result: dict, stages: tuple[str, ...]) -> str:
    m = result["machine"]
    out = [
        f"Machine: {m['cpu']}, {m['cores_visible']} cores visible, {m['pinning']}; 2 threads; "
        f"onnxruntime {m['onnxruntime']}, torch {m['torch']}, numpy {m['numpy']}, Python {m['python']}.",
        "",
        *([f"Models: {result['models']}.", ""] if result.get("models") else []),
        "End to end, in-memory scene to world-frame predictions (ms):",
        "",
        "| case | lanes | agents | backend | p50 | p90 | p99 | min | max | torch / this (p50) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in result["cases"].items():
        torch_p50 = row["backends"].get(TORCH, {}).get("e2e_ms", {}).get("p50")
        for b, r in row["backends"].items():
            e = r["e2e_ms"]
            ratio = f"{torch_p50 / e['p50']:.2f}x" if torch_p50 else ""
            out.append(
                f"| {name} | {row['info']['lanes']} | {row['info']['agents']} | {b} | {e['p50']:.1f} | "
                f"{e['p90']:.1f} | {e['p99']:.1f} | {e['min']:.1f} | {e['max']:.1f} | {ratio} |"
            )
    out += [
        "",
        "Per stage, p50 (ms), onnxruntime / torch eager; scene load is the JSON file parse and validation:",
        "",
        "| case | scene load | " + " | ".join(stages) + " |",
        "|---|---|" + "---|" * len(stages),
    ]
    for name, row in result["cases"].items():
        o, t = row["backends"][ORT]["stage_p50_ms"], row["backends"][TORCH]["stage_p50_ms"]
        cells = [f"{o[s]:.1f} / {t[s]:.1f}" for s in stages]
        out.append(f"| {name} | {row['scene_load_ms']['p50']:.1f} | " + " | ".join(cells) + " |")
    peak = result["matmul_peak_gflops"]
    out += [
        "",
        f"Graph work per prediction (GFLOP, counted from the shapes) and the share of the measured fp32 "
        f"matmul peak ({peak:.0f} GFLOP/s) that onnxruntime reaches:",
        "",
        "| case | " + " | ".join(g for g in ("encoder", "scorer 3s", "scorer 5s", "scorer 8s", "completer")) + " |",
        "|---|" + "---|" * 5,
    ]
    for name, row in result["cases"].items():
        o = row["backends"][ORT]["stage_p50_ms"]
        cells = []
        for g in ("encoder", "scorer 3s", "scorer 5s", "scorer 8s", "completer"):
            f = row["flops"].get(g, 0.0)
            share = f / (o[g] / 1e3) / 1e9 / peak if o[g] > 0 else 0.0
            cells.append(f"{f / 1e9:.2f} ({100 * share:.0f}%)")
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    prod = result.get("products")
    if prod:
        sh = prod["shapes"]
        out += [
            "",
            f"numpy's BLAS alone on the graphs' main products, for the first target of {prod['case']} "
            f"(P = {sh['P']} polylines of V = {sh['V']} vectors, G = {sh['G']} candidates at 8 s), against the "
            f"{peak:.0f} GFLOP/s peak:",
            "",
            "| product | m x k @ k x n | GFLOP/s | share of peak |",
            "|---|---|---|---|",
        ]
        for name, r in prod["rates"].items():
            m, k, n = r["mkn"]
            out.append(f"| {name} | {m} x {k} @ {k} x {n} | {r['gflops']:.0f} | {100 * r['gflops'] / peak:.0f}% |")
    if result.get("streaming"):
        out += [
            "",
            "Streaming (onnxruntime): the next frame of a `StreamingPredictor` (the same map, the next step) against a",
            "cold prediction of the same frame, interleaved:",
            "",
            "| case | targets | frames | cold p50 (ms) | next frame p50 (ms) | next / cold (median of pairs) |",
            "|---|---|---|---|---|---|",
        ]
        for name, r in result["streaming"].items():
            out.append(
                f"| {name} | {r['targets']} | {r['frames']} | {r['cold_p50_ms']:.1f} | {r['next_p50_ms']:.1f} | "
                f"{r['ratio']:.2f} |"
            )
    out += [
        "",
        "Cold start (process start to the first prediction of one scene, best of 3) and peak RSS:",
        "",
        "| process | seconds | peak RSS (MB) |",
        "|---|---|---|",
    ]
    for name, r in result["cold_start"].items():
        out.append(f"| {name} | {r['seconds']:.2f} | {r['peak_rss_mb']:.0f} |")
    if "throughput" not in result:
        return "\n".join(out + ["", "Throughput: not measured (`--throughput-scenes 0`)."])
    out += [
        "",
        "Throughput of `densetnt-rt predict` on a folder of synthetic scenes:",
        "",
        "| workers | scenes | targets | seconds | targets/s | peak RSS of the main process (MB) |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in result["throughput"].items():
        out.append(
            f"| {name} | {r['scenes']} | {r['targets']} | {r['seconds']:.1f} | {r['targets_per_s']:.1f} | "
            f"{r['peak_rss_mb']:.0f} |"
        )
    return "\n".join(out)


def plot_curve(result: dict, path: Path) -> None:
    """End-to-end p50 against the number of lane polylines in the scene, per backend and target count."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    series: dict[tuple[str, int], list[tuple[int, float]]] = {}
    for name, row in result["cases"].items():
        if not name.startswith("synthetic"):
            continue
        for b, r in row["backends"].items():
            n = 1 if row["info"]["targets"] == 1 else 8  # a small scene may have fewer than 8 vehicles
            series.setdefault((b, n), []).append((row["info"]["lanes"], r["e2e_ms"]["p50"]))
    for (b, n), pts in sorted(series.items()):
        pts.sort()
        ax.plot(
            [p[0] for p in pts],
            [p[1] for p in pts],
            marker="o",
            label=f"{b}, {'1 target' if n == 1 else 'up to 8 targets'}",
        )
    ax.set_xscale("log")
    ax.set_xlabel("lane polylines in the scene")
    ax.set_ylabel("end-to-end p50 (ms)")
    ax.set_title("Latency against scene size (2 cores)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
