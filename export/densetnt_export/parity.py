"""onnxruntime against eager torch: the ONNX checker, then both backends on identical inputs.

Inputs come from synthetic batches at sizes unlike the export sizes (:data:`~densetnt_export.inputs.PARITY_SIZES`,
so the dynamic axes are exercised) and from scenes run through the runtime's :class:`~densetnt_rt.predictor.Predictor`
on the torch backend, whose every graph call is recorded and replayed on onnxruntime. Each scene is also decoded
end to end on both backends and the world trajectories compared.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import onnx

from densetnt_export.config import BundleConfig
from densetnt_export.inputs import PARITY_SIZES, synthetic_inputs
from densetnt_export.recording import GraphCall, RecordingBackend, run_call
from densetnt_export.signature import GraphSignature
from densetnt_rt.backend import DEFAULT_HORIZONS_S, Backend
from densetnt_rt.predictor import ModelSpec, Predictor
from densetnt_rt.scene import Scene

SAME_GOAL_M = 1e-3  # goals of the two backends this close are the same pick (candidates lie >= 1 m apart)
MAX_DIVERGENT_SHARE = 0.1  # scenes whose decodes may pick different goals (near-ties in NMS under 1e-4 log-prob)


class ParityError(RuntimeError):
    """onnxruntime and torch disagree beyond tolerance, or a graph fails the ONNX checker."""


@dataclass(frozen=True)
class Tolerances:
    """Maximum absolute differences allowed: goal log-probabilities, trajectories (m), encoder features."""

    log_probs: float = 1e-4
    trajectories_m: float = 1e-3
    features: float = 1e-4

    def for_output(self, name: str) -> float:
        return {"log_probs": self.log_probs, "trajectories": self.trajectories_m}.get(name, self.features)


@dataclass
class ParityReport:
    """max_abs_diff: per graph output, the largest |onnxruntime - torch| over every case; cases: per case
    (synthetic size or scene) the same per output; decoded: per scene the largest difference of the decoded
    world trajectories, and whether both backends picked the same goal sets. A NaN difference stays NaN."""

    tolerances: Tolerances
    max_abs_diff: dict[str, float] = field(default_factory=dict)
    cases: list[dict] = field(default_factory=list)
    decoded: list[dict] = field(default_factory=list)

    def add_case(self, name: str, kind: str, diffs: dict[str, float]) -> None:
        self.cases.append({"case": name, "kind": kind, "max_abs_diff": diffs})
        for k, v in diffs.items():
            self.max_abs_diff[k] = _worst(v, self.max_abs_diff.get(k, 0.0))

    def failures(self) -> list[str]:
        """Every output beyond tolerance; every scene decoded to the same goals but trajectories further apart
        than the trajectory tolerance; and more scenes decoded to different goals than near-ties in NMS explain
        (:data:`MAX_DIVERGENT_SHARE` of the scenes, at least one)."""
        bad = [
            f"{c['case']}: {k} differs by {v:.3g} (> {self.tolerances.for_output(k):g})"
            for c in self.cases
            for k, v in c["max_abs_diff"].items()
            if not v <= self.tolerances.for_output(k)
        ]
        bad += [
            f"scene {d['scene']}: decoded trajectories differ by {d['trajectories_m']:.3g} m"
            for d in self.decoded
            if d["same_goals"] and not d["trajectories_m"] <= self.tolerances.trajectories_m
        ]
        divergent = [d["scene"] for d in self.decoded if not d["same_goals"]]
        if len(divergent) > max(1, int(MAX_DIVERGENT_SHARE * len(self.decoded))):
            bad.append(
                f"{len(divergent)} of {len(self.decoded)} scenes decode to different goals on onnxruntime "
                f"and torch ({', '.join(divergent[:5])}): more than near-ties explain"
            )
        return bad

    def to_dict(self) -> dict:
        return {
            "tolerances": asdict(self.tolerances),
            "max_abs_diff": self.max_abs_diff,
            "decoded": self.decoded,
            "cases": self.cases,
        }


def check_onnx(paths: Sequence[Path]) -> None:
    """``onnx.checker`` with full shape inference on every graph file."""
    for p in paths:
        try:
            onnx.checker.check_model(str(p), full_check=True)
        except (onnx.checker.ValidationError, onnx.shape_inference.InferenceError) as e:
            raise ParityError(f"{p}: onnx.checker: {str(e).splitlines()[0]}") from None


def output_diffs(call: GraphCall, sig: GraphSignature, got: tuple[np.ndarray, ...]) -> dict[str, float]:
    """Max |got - call.outputs| per output; log-probs only over real goals (padding is a constant in both)."""
    diffs = {}
    for spec, ref, out in zip(sig.outputs, call.outputs, got):
        if out.shape != ref.shape:
            diffs[spec.name] = float("inf")
            continue
        d = np.abs(out.astype(np.float64) - ref.astype(np.float64))
        if spec.name == "log_probs":
            d = d[np.broadcast_to(call.inputs[sig.input_names.index("goal_mask")][:, None, :], d.shape)]
        diffs[spec.name] = float(d.max()) if d.size else 0.0
    return diffs


def _worst(a: float, b: float) -> float:
    """The larger difference; NaN (a broken output) wins."""
    return a if (a != a or a >= b) else b


def _merge(a: dict[str, float], b: dict[str, float]) -> dict[str, float]:
    return {k: _worst(a.get(k, 0.0), b.get(k, 0.0)) for k in a.keys() | b.keys()}


def synthetic_calls(reference: Backend, sigs: dict[str, GraphSignature], seed: int = 0) -> list[tuple[str, GraphCall]]:
    """Every graph (the scorer at each stage) at every size of PARITY_SIZES, outputs from ``reference``. Each
    call's inputs come from its own seed (size, graph, stage), so a bundle with more graphs keeps the same cases
    for the ones it shares with another."""
    calls = []
    for i, sizes in enumerate(PARITY_SIZES):
        tag = ",".join(f"{k}={v}" for k, v in sizes.items())
        for name, sig in sigs.items():
            staged = "stage" in sig.input_names
            for stage in (0, 1, 2) if staged else (0,):
                rng = np.random.default_rng([seed, i, zlib.crc32(name.encode()), stage])
                x = tuple(synthetic_inputs(sig, sizes, rng, stage).values())
                suffix = f" stage {stage}" if staged else ""
                calls.append((f"synthetic {name}{suffix} [{tag}]", GraphCall(name, x, run_call(reference, name, x))))
    return calls


def _predictor(
    backend: Backend,
    cfg: BundleConfig,
    dt_s: float,
    future_steps: int,
    horizons_s: tuple[float, ...],
    goal_radius_m: float = 0.0,
    map_only: bool = False,
) -> Predictor:
    spec = ModelSpec(
        agent_type=cfg.agent_type,
        backend=backend,
        vectoriser=cfg.vectoriser,
        goals=cfg.goals,
        decode=cfg.decode,
        dt_s=dt_s,
        future_steps=future_steps,
        info={},
        horizons_s=horizons_s,
        goal_radius_m=goal_radius_m,  # as the deployed spec reads it from model.json: each call cut to its goals
        map_only=map_only,
    )
    return Predictor({cfg.agent_type: spec})


def compare_scene(
    scene: Scene,
    name: str,
    torch_backend: Backend,
    ort_backend: Backend,
    sigs: dict[str, GraphSignature],
    cfg: BundleConfig,
    dt_s: float,
    future_steps: int,
    horizons_s: tuple[float, ...] = DEFAULT_HORIZONS_S,
    goal_radius_m: float = 0.0,
    map_only: bool = False,
) -> tuple[list[GraphCall], dict[str, float], dict]:
    """Predict ``scene`` on both backends. Returns the torch graph calls, the per-output diffs of replaying them on
    onnxruntime, and the decoded comparison ``{"scene", "targets", "trajectories_m", "same_goals"}``."""
    recorder = RecordingBackend(torch_backend)
    ref = _predictor(recorder, cfg, dt_s, future_steps, horizons_s, goal_radius_m, map_only).predict(scene, name)
    got = _predictor(ort_backend, cfg, dt_s, future_steps, horizons_s, goal_radius_m, map_only).predict(scene, name)
    diffs: dict[str, float] = {}
    for call in recorder.calls:
        diffs = _merge(diffs, output_diffs(call, sigs[call.graph], run_call(ort_backend, call.graph, call.inputs)))
    traj = max((float(np.abs(a.trajectories - b.trajectories).max()) for a, b in zip(ref, got)), default=0.0)
    # the same goals: the same candidates picked (sub-grid refined goals are weighted means, equal to float noise)
    same = all(
        a.goals.shape == b.goals.shape and np.abs(a.goals - b.goals).max(initial=0.0) <= SAME_GOAL_M
        for a, b in zip(ref, got)
    )
    return recorder.calls, diffs, {"scene": name, "targets": len(ref), "trajectories_m": traj, "same_goals": same}


def check_parity(
    torch_backend: Backend,
    ort_backend: Backend,
    sigs: dict[str, GraphSignature],
    cfg: BundleConfig,
    dt_s: float,
    future_steps: int,
    scenes: Sequence[tuple[str, Scene]] = (),
    tolerances: Tolerances = Tolerances(),
    strict: bool = True,
    horizons_s: tuple[float, ...] = DEFAULT_HORIZONS_S,
    goal_radius_m: float = 0.0,
    map_only: bool = False,
) -> ParityReport:
    """Compare the backends on synthetic batches and on ``scenes`` ((name, scene) pairs). With ``strict``,
    raise :class:`ParityError` listing every output beyond tolerance."""
    report = ParityReport(tolerances)
    for case, call in synthetic_calls(torch_backend, sigs):
        report.add_case(
            case, "synthetic", output_diffs(call, sigs[call.graph], run_call(ort_backend, call.graph, call.inputs))
        )
    for name, scene in scenes:
        _, diffs, decoded = compare_scene(
            scene, name, torch_backend, ort_backend, sigs, cfg, dt_s, future_steps, horizons_s, goal_radius_m, map_only
        )
        report.add_case(f"scene {name}", "scene", diffs)
        report.decoded.append(decoded)
    if strict and report.failures():
        raise ParityError("onnxruntime differs from torch: " + "; ".join(report.failures()))
    return report
