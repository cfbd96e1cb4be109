"""Property-based mutation of valid scene documents: every mutant either loads, vectorises and gets finite goal
candidates, or fails with one InputError line naming the file. Never another exception."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from densetnt_rt.errors import InputError
from densetnt_rt.goals import GoalConfig, sample_goals
from densetnt_rt.scene import scene_from_dict, scene_to_dict
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets
from tests.scenes import straight_road_scene

BASE = scene_to_dict(straight_road_scene())
JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.just([]),
    st.just({}),
    st.just([[1.0, 2.0]]),
    st.just([[0.0] * 6]),
    st.just(1e7),
    st.just(-1e7),
    st.lists(st.floats(-1e3, 1e3), max_size=7),
)


def _paths(doc, prefix=()):
    """Every (path) to a value inside the document."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:4]):
            yield from _paths(v, prefix + (i,))


PATHS = [p for p in _paths(BASE) if p]


def _set(doc, path, value, delete=False):
    node = doc
    for key in path[:-1]:
        node = node[key]
    if delete and isinstance(node, dict):
        del node[path[-1]]
    elif delete and isinstance(node, list):
        node.pop(path[-1])
    else:
        node[path[-1]] = value


def _check(doc) -> None:
    try:
        scene = scene_from_dict(doc, "mutant.json")
    except InputError as e:
        msg = str(e)
        assert msg.startswith("mutant.json: ") and "\n" not in msg
        return
    prepared = prepare_scene(scene, VectoriserConfig())
    batch = vectorise_targets(prepared, scene.targets)
    assert np.isfinite(batch.vectors).all()
    goals = sample_goals(prepared, scene.targets, GoalConfig())
    assert goals.mask.any(axis=1).all() and np.isfinite(goals.points).all()


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(PATHS), JUNK, st.booleans()), min_size=1, max_size=3))
def test_mutated_documents_load_or_fail_with_one_line(mutations):
    doc = copy.deepcopy(BASE)
    for path, value, delete in mutations:
        try:
            _set(doc, path, value, delete)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced the parent
    _check(doc)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(st.integers(0, len(json.dumps(BASE)) - 1))
def test_truncated_json_fails_with_one_line(cut):
    text = json.dumps(BASE)[:cut]
    try:
        json.loads(text)
    except json.JSONDecodeError:
        pass
    else:
        return
    import pathlib
    import tempfile

    from densetnt_rt.scene.io import load_scene

    with tempfile.TemporaryDirectory() as d:
        p = pathlib.Path(d) / "cut.json"
        p.write_text(text)
        try:
            load_scene(p)
        except InputError as e:
            assert str(e).startswith(str(p)) and "\n" not in str(e)
        else:
            raise AssertionError("a truncated document loaded")


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.floats(-1e7, 1e7), st.floats(-1e7, 1e7), st.floats(-math.pi, math.pi))
def test_extreme_coordinates_vectorise_the_same(dx, dy, angle):
    from tests.runtime.test_vectoriser import _rigid

    scene = straight_road_scene(length_m=200.3)  # no lane point exactly on the submap circle
    moved = _rigid(scene, angle, (dx, dy))
    a = vectorise_targets(prepare_scene(scene, VectoriserConfig()), scene.targets)
    b = vectorise_targets(prepare_scene(moved, VectoriserConfig()), scene.targets)
    np.testing.assert_allclose(a.vectors, b.vectors, atol=5e-3)  # float64 at 1e7 m keeps ~1e-9 relative
