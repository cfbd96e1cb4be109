"""The pack committed inside the runtime loads (every manifest checked) and predicts the shipped example scenes:
one bundle per agent type, each target K = 6 finite modes whose probabilities sum to 1, starting near the target,
and exactly the goals and probabilities stored when the pack was installed (scripts/pack_snapshot.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import densetnt_rt
from densetnt_rt.model.pack import default_pack, find_manifests
from densetnt_rt.predictor import Predictor
from densetnt_rt.scene.io import load_scene

EXAMPLES = Path(densetnt_rt.__file__).parent / "examples"
SNAPSHOT = Path(__file__).parent / "data" / "default_pack_examples.json"


def test_the_committed_pack_has_a_checked_bundle_per_agent_type():
    manifests = find_manifests(default_pack())
    assert sorted(m.agent_type for m in manifests) == ["cyclist", "pedestrian", "vehicle"]
    for m in manifests:
        assert m.decode.k == 6 and m.horizons_s == (3.0, 5.0, 8.0)


def test_the_committed_pack_predicts_the_example_scenes():
    predictor = Predictor.load()
    scenes = sorted(EXAMPLES.glob("*.json.gz"))
    assert scenes
    for path in scenes:
        scene = load_scene(path)
        preds = predictor.predict(scene, path.name)
        assert [p.track_id for p in preds] == list(scene.targets)
        for p in preds:
            assert p.trajectories.shape == (6, 80, 2) and np.isfinite(p.trajectories).all()
            np.testing.assert_allclose(p.probabilities.sum(), 1.0, rtol=1e-6)
            now = scene.track(p.track_id).states[scene.current_index, :2]
            speed = float(np.hypot(*scene.track(p.track_id).states[scene.current_index, 3:5]))
            first = np.linalg.norm(p.trajectories[:, 0] - now, axis=1)
            assert first.max() < 1.0 + 0.3 * speed, "the first step (0.1 s) starts at the target"


def test_the_committed_pack_predicts_what_was_stored_when_it_was_installed():
    stored = json.loads(SNAPSHOT.read_text())
    assert stored["models"] == {m.agent_type: m.raw["model_id"] for m in find_manifests(default_pack())}, (
        "a new pack was installed without scripts/pack_snapshot.py"
    )
    predictor = Predictor.load()
    for name, targets in stored["scenes"].items():
        preds = predictor.predict(load_scene(EXAMPLES / name), name)
        assert [p.track_id for p in preds] == list(targets)
        for p in preds:
            want = targets[p.track_id]
            assert p.model == want["model"]
            np.testing.assert_allclose(p.probabilities, want["probabilities"], atol=2e-6)
            np.testing.assert_allclose(p.goals, want["goals"], atol=2e-3)  # stored to 1 mm
