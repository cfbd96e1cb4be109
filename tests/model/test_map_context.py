"""``model.map_context: map``: a map polyline's encoding and a goal cell's shared context depend on the map alone
(agents moved, added or changed leave them as they are), agents still see the map, and the config guards it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from densetnt.model.densetnt import agent_polylines
from densetnt_rt.errors import ConfigError
from densetnt_rt.vectorise import features as F
from densetnt_rt.vectorise.features import agent_polylines as agent_polylines_np
from tests.model.inputs import V, tiny_model

SHARED = dict(
    subgraph_depth=1, encoder="scene", global_radius_m=50.0, goal_radius_m=12.0, goal_context="shared", goal_heads=2
)
AGENTS, P = 3, 9


def _scene(seed: int):
    """vectors (1, P, V, F) with the first AGENTS polylines of kind agent, the rest lanes; masks; poses (1, P, 4)."""
    g = torch.Generator().manual_seed(seed)
    vectors = torch.randn(1, P, V, F.NUM_FEATURES, generator=g)
    vectors[..., F.KIND : F.KIND + len(F.KINDS)] = 0.0
    vectors[:, :AGENTS, :, F.KIND] = 1.0
    vectors[:, AGENTS:, :, F.KIND + 1] = 1.0
    vector_mask = torch.ones(1, P, V, dtype=torch.bool)
    vector_mask[0, 1, 6:] = False
    xy = torch.randn(1, P, 2, generator=g) * 10.0
    th = torch.rand(1, P, generator=g) * 2 * math.pi
    poses = torch.cat([xy, th.cos()[..., None], th.sin()[..., None]], -1)
    return vectors, vector_mask, vector_mask.any(-1), poses


def _moved_agents(vectors, poses, seed: int = 7):
    g = torch.Generator().manual_seed(seed)
    v, p = vectors.clone(), poses.clone()
    v[:, :AGENTS, :, : F.KIND] += torch.randn(1, AGENTS, V, F.KIND, generator=g) * 3.0
    p[:, :AGENTS, :2] += torch.randn(1, AGENTS, 2, generator=g) * 5.0
    return v, p


def test_the_agent_polylines_agree_between_torch_and_numpy():
    vectors, vmask, _, _ = _scene(0)
    vmask[0, 4] = False  # a padded polyline is not an agent
    t = agent_polylines(vectors, vmask)[0].numpy()
    n = agent_polylines_np(vectors.numpy(), vmask.numpy())[0]
    assert t.tolist() == n.tolist() == [True] * AGENTS + [False] * (P - AGENTS)


@pytest.mark.parametrize("context", ["map", "joint"])
def test_map_elements_and_goal_contexts_depend_on_the_map_alone(context):
    model = tiny_model(map_context=context, **SHARED)
    vectors, vmask, pmask, poses = _scene(1)
    moved, moved_poses = _moved_agents(vectors, poses)
    goals = torch.randn(1, 20, 2, generator=torch.Generator().manual_seed(3)) * 8.0
    with torch.no_grad():
        outs = []
        for v, p in ((vectors, poses), (moved, moved_poses)):
            feats, _ = model.encode(v, vmask, pmask, p)
            gmask = model.context_mask(v, vmask, pmask)
            stage = torch.tensor([1])
            outs.append((feats, model.goal_context_of(stage, goals, feats[:, 1], gmask)))
    (f0, c0), (f1, c1) = outs
    map_same = torch.allclose(f0[:, :, AGENTS:], f1[:, :, AGENTS:], atol=1e-5)
    ctx_same = torch.allclose(c0, c1, atol=1e-5)
    assert (map_same, ctx_same) == ((True, True) if context == "map" else (False, False))
    assert not torch.allclose(f0[:, :, :AGENTS], f1[:, :, :AGENTS], atol=1e-3)  # agents still change


def test_agents_still_attend_to_the_map():
    model = tiny_model(map_context="map", **SHARED)
    vectors, vmask, pmask, poses = _scene(2)
    lanes = vectors.clone()
    lanes[:, AGENTS:, :, : F.KIND] += 2.0
    with torch.no_grad():
        a = model.encode(vectors, vmask, pmask, poses)[0][:, :, :AGENTS]
        b = model.encode(lanes, vmask, pmask, poses)[0][:, :, :AGENTS]
    assert not torch.allclose(a, b, atol=1e-3)


def test_the_training_forward_reads_map_elements_only_in_the_goal_context():
    model = tiny_model(map_context="map", **SHARED)
    vectors, vmask, pmask, poses = _scene(3)
    goals = torch.randn(1, 15, 2, generator=torch.Generator().manual_seed(4)) * 8.0
    true_goals = torch.randn(1, 3, 2, generator=torch.Generator().manual_seed(5)) * 8.0
    args = (goals, torch.ones(1, 15, dtype=torch.bool), true_goals, torch.ones(1, 3, dtype=torch.bool))
    with torch.no_grad():
        lp, _ = model(vectors, vmask, pmask, *args, poses=poses)
        feats, ctx = model.encode(vectors, vmask, pmask, poses)
        stage = torch.tensor([0])
        context = model.goal_context_of(stage, goals, feats[:, 0], pmask & ~agent_polylines(vectors, vmask))
        pm = torch.zeros(1, 1, 2, dtype=torch.bool)
        want = model.score_context(stage, goals, args[1], context, ctx[:, 0], true_goals[:, None, :2], pm)
    np.testing.assert_allclose(lp[:, 0].numpy(), want[:, 0].numpy(), atol=1e-5)


def test_map_context_needs_the_shared_goal_context():
    with pytest.raises(ConfigError, match="map_context=map belongs to goal_context=shared"):
        tiny_model(map_context="map", encoder="scene", global_radius_m=50.0, goal_radius_m=12.0)
    with pytest.raises(ConfigError, match="map_context must be"):
        tiny_model(map_context="agents", **SHARED)


def test_the_map_and_the_agents_encoded_apart_equal_the_whole_row():
    model = tiny_model(map_context="map", **SHARED)
    vectors, vmask, pmask, poses = _scene(5)
    pmask[0, P - 1] = False  # a padded map polyline
    vmask[0, P - 1] = False
    with torch.no_grad():
        whole, ctx = model.encode(vectors, vmask, pmask, poses)
        m = slice(AGENTS, None)
        map_x, map_feats = model.encode_map(vectors[:, m], vmask[:, m], pmask[:, m], poses[:, m])
        a = slice(None, AGENTS)
        agents, actx = model.encode_agents(
            vectors[:, a], vmask[:, a], pmask[:, a], poses[:, a], map_x, poses[:, m], pmask[:, m]
        )
    np.testing.assert_allclose(map_feats.numpy(), whole[:, :, m].numpy(), atol=1e-5)
    np.testing.assert_allclose(agents.numpy(), whole[:, :, a].numpy(), atol=1e-5)
    np.testing.assert_allclose(actx.numpy(), ctx.numpy(), atol=1e-5)


def test_a_joint_model_cannot_encode_the_map_apart():
    model = tiny_model(**SHARED)
    vectors, vmask, pmask, poses = _scene(6)
    with pytest.raises(ValueError, match="map_context: map"):
        model.encode_map(vectors, vmask, pmask, poses)
