"""onnxruntime against torch on real, hand and synthetic inputs at sizes unlike the export sizes; the decoded
trajectories of both backends through densetnt_rt.pipeline.decode; ParityError when they disagree."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from densetnt.model import DenseTNT, TorchBackend
from densetnt_export.bundle import export_bundle
from densetnt_export.config import BundleConfig
from densetnt_export.inputs import EXPORT_SIZES, PARITY_SIZES
from densetnt_export.parity import ParityError, ParityReport, Tolerances, check_parity, compare_scene
from densetnt_export.signature import graph_signatures
from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.model.manifest import read_manifest
from densetnt_rt.model.ort_backend import OrtBackend
from densetnt_rt.pipeline import DecodeConfig, decode
from densetnt_rt.scene.model import VX
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets
from tests.conftest import SHARED_DATA
from tests.export.conftest import real_scene, tiny_model

LOG_PROB_TOL, TRAJ_TOL_M = 1e-4, 1e-3


@pytest.fixture(scope="module")
def ort(bundle) -> OrtBackend:
    return OrtBackend(read_manifest(bundle / "model.json"))


def _scene_parity(kind_or_scene, model, ort):
    scene = real_scene(kind_or_scene) if isinstance(kind_or_scene, str) else kind_or_scene
    if scene is None:
        pytest.skip(f"recorded {kind_or_scene} scene not found under {SHARED_DATA}")
    sigs = graph_signatures(model.config)
    # every candidate scored (no reach pruning): the large G these tests want, and the untrained model's flat
    # scores then hold no near-ties that torch and onnxruntime could break differently within tolerance
    cfg = BundleConfig(decode=DecodeConfig(reach_m=0.0))
    calls, diffs, decoded = compare_scene(scene, "s", TorchBackend(model), ort, sigs, cfg, 0.1, 80)
    return calls, diffs, decoded


def _dynamic_sizes_used(calls) -> dict[str, set[int]]:
    """The P, G, M and Z sizes of recorded calls."""
    sizes = {"P": set(), "G": set(), "M": set(), "Z": set()}
    for c in calls:
        if c.graph == "encoder":
            sizes["P"].add(c.inputs[0].shape[1])
        elif c.graph == "goal_scorer":
            sizes["G"].add(c.inputs[1].shape[1])
            sizes["M"].add(c.inputs[6].shape[1])
        else:
            sizes["Z"].add(c.inputs[0].shape[1])
    return sizes


@pytest.mark.parametrize("kind", ["waymo", "av2"])
def test_recorded_scenes_match_within_tolerance_at_sizes_unlike_the_export(kind, model, ort):
    calls, diffs, decoded = _scene_parity(kind, model, ort)
    used = _dynamic_sizes_used(calls)
    for axis, values in used.items():
        assert EXPORT_SIZES[axis] not in values, f"{axis} {values} includes the export size"
    # M: 1 row at 3 s, N = 6 at 5 s, at 8 s the best 6 prefixes, then 12, then the last 18 where needed
    assert min(used["P"]) > 100 and min(used["G"]) > 1000 and {1, 6} <= used["M"] <= {1, 6, 12, 18}
    assert diffs["log_probs"] <= LOG_PROB_TOL and diffs["trajectories"] <= TRAJ_TOL_M
    assert diffs["element_features"] <= 1e-4
    assert decoded["same_goals"] and decoded["trajectories_m"] <= TRAJ_TOL_M


def test_sub_grid_refined_goals_of_the_two_backends_count_as_the_same_goals(model, ort):
    """Refined goals are probability-weighted means: torch and onnxruntime give them to float noise, which is the
    same pick (the pedestrian recipe refines; an exact comparison failed every scene of its export)."""
    from tests.scenes import straight_road_scene

    sigs = graph_signatures(model.config)
    cfg = BundleConfig(decode=DecodeConfig(reach_m=0.0, refine_radius_m=1.5))
    scene = straight_road_scene(heading_rad=0.4, offset=(300.0, 90.0))
    _, _, decoded = compare_scene(scene, "s", TorchBackend(model), ort, sigs, cfg, 0.1, 80)
    assert decoded["same_goals"] and decoded["trajectories_m"] <= TRAJ_TOL_M


@pytest.mark.parametrize("heading", [0.0, 2.3])
def test_hand_scenes_match_within_tolerance(heading, model, ort):
    from tests.scenes import straight_road_scene

    _, diffs, decoded = _scene_parity(straight_road_scene(heading_rad=heading, offset=(300.0, 90.0)), model, ort)
    assert diffs["log_probs"] <= LOG_PROB_TOL and diffs["trajectories"] <= TRAJ_TOL_M
    assert decoded["targets"] == 1 and decoded["same_goals"]


def test_synthetic_sizes_differ_from_the_export_sizes_on_every_axis():
    for sizes in PARITY_SIZES:
        assert all(sizes[k] != v for k, v in EXPORT_SIZES.items())


def test_export_time_report_covers_every_synthetic_size_and_graph(exported):
    cases = [c["case"] for c in exported.parity.cases if c["kind"] == "synthetic"]
    assert len(cases) == len(PARITY_SIZES) * 5  # encoder, scorer at 3 stages, completer
    assert any("B=1,P=1,V=1,G=1,M=1,Z=1" in c for c in cases)


@pytest.fixture(scope="module")
def peaky(tmp_path_factory) -> tuple[DenseTNT, OrtBackend]:
    """A tiny model with its goal logits scaled x50 (peaked like a trained one's) and its bundle: the tiny
    model's flat scores hold near-ties (1e-6 apart) that torch and onnxruntime may break either way."""
    m = tiny_model(seed=1)
    with torch.no_grad():
        m.scorer.out.weight.mul_(50.0)
    out = tmp_path_factory.mktemp("peaky") / "vehicle"
    export_bundle(m, BundleConfig(), out, scenes=[])
    return m, OrtBackend(read_manifest(out / "model.json"))


@pytest.mark.parametrize("variant", ["tiny model, every candidate", "peaky model, reach pruning"])
def test_torch_and_onnxruntime_decode_to_the_same_trajectories(variant, model, ort, peaky, scenes):
    vcfg, gcfg = VectoriserConfig(), GoalConfig()
    dcfg = DecodeConfig(reach_m=0.0) if variant.startswith("tiny") else DecodeConfig()
    if variant.startswith("peaky"):
        model, ort = peaky
    for name, scene in scenes:
        obs = scene.observed()
        prep = prepare_scene(obs, vcfg)
        ids = list(obs.targets)
        vb, gb = vectorise_targets(prep, ids), sample_goals(prep, ids, gcfg)
        speed = np.linalg.norm(prep.hist[[prep.agent_ids.index(t) for t in ids], -1, VX : VX + 2], axis=1)
        ref = decode(TorchBackend(model), vb, gb, speed, dcfg)
        got = decode(ort, vb, gb, speed, dcfg)
        assert ref.trajectories.shape == (len(ids), 6, 80, 2), name
        for a, b in zip(ref.stage_goals, got.stage_goals):
            np.testing.assert_array_equal(a, b, err_msg=name)
        assert np.abs(ref.trajectories - got.trajectories).max() <= TRAJ_TOL_M, name
        np.testing.assert_allclose(ref.probabilities, got.probabilities, atol=1e-4, err_msg=name)


def test_parity_raises_when_onnxruntime_and_torch_disagree(model, ort):
    drifted = tiny_model()
    with torch.no_grad():
        drifted.scorer.out.bias.add_(5.0)  # shifts every logit: no log-prob changes, still within tolerance
        drifted.completer.out.bias[0] += 1e-2  # x offset of step 0, divided by coord_scale 0.1: +0.1 m
    sigs = graph_signatures(model.config)
    with pytest.raises(ParityError, match="completer .* trajectories differs by 0.1"):
        check_parity(TorchBackend(drifted), ort, sigs, BundleConfig(), 0.1, 80)
    report = check_parity(TorchBackend(drifted), ort, sigs, BundleConfig(), 0.1, 80, strict=False)
    assert report.max_abs_diff["trajectories"] == pytest.approx(0.1, rel=1e-2)
    assert report.max_abs_diff["log_probs"] <= LOG_PROB_TOL and report.max_abs_diff["element_features"] <= 1e-4
    report.tolerances = Tolerances(trajectories_m=0.2)
    assert report.failures() == []


def test_a_nan_output_is_a_failure_and_is_not_hidden_by_the_maximum():
    report = ParityReport(Tolerances())
    report.add_case("a", "synthetic", {"log_probs": 1e-6})
    report.add_case("b", "synthetic", {"log_probs": float("nan")})
    report.add_case("c", "synthetic", {"log_probs": 2e-6})
    assert np.isnan(report.max_abs_diff["log_probs"])
    assert report.failures() == ["b: log_probs differs by nan (> 0.0001)"]


def test_decodes_to_different_goals_fail_beyond_what_near_ties_explain():
    report = ParityReport(Tolerances())
    for k in range(20):  # 20 scenes: up to 2 may pick different goals (near-ties), a third fails the check
        report.decoded.append(
            {"scene": f"s{k}", "targets": 1, "trajectories_m": 5.0 if k < 3 else 1e-5, "same_goals": k >= 3}
        )
    assert report.failures() == [
        "3 of 20 scenes decode to different goals on onnxruntime and torch (s0, s1, s2): more than near-ties explain"
    ]
    report.decoded[0]["same_goals"] = True
    report.decoded[0]["trajectories_m"] = 1e-5
    assert report.failures() == []
