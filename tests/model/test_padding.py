"""Padding never changes a real output: padded polylines, vectors, goals, prefixes, prefix slots, goal sets,
whatever garbage they hold (to 1e-6), and an all-padding polyline pools to zeros without NaN."""

from __future__ import annotations

import torch

from tests.model.inputs import F, V, goal_inputs, scene_inputs, tiny_model

TOL = dict(atol=1e-6, rtol=0.0)


def _pad_polylines(vectors, vmask, pmask, extra: int):
    b = vectors.shape[0]
    junk = torch.randn(b, extra, V, F) * 1e3
    mask = torch.zeros(b, extra, V, dtype=torch.bool)
    return (torch.cat([vectors, junk], 1), torch.cat([vmask, mask], 1), torch.cat([pmask, mask.any(-1)], 1))


def _encode(model, *args):
    with torch.no_grad():
        return model.encode(*args)


def test_encode_ignores_padded_polylines_and_vectors():
    model = tiny_model()
    vectors, vmask, pmask = scene_inputs(b=2, p=6)
    e, c = _encode(model, vectors, vmask, pmask)
    e2, c2 = _encode(model, *_pad_polylines(vectors, vmask, pmask, extra=5))
    torch.testing.assert_close(e2[:, :, :6], e, **TOL)
    torch.testing.assert_close(c2, c, **TOL)
    assert torch.all(e2[:, :, 6:] == 0)
    changed = vectors.clone()
    changed[~vmask] = torch.randn(int((~vmask).sum()), F) * 1e4  # new garbage in every padded vector
    e3, _ = _encode(model, changed, vmask, pmask)
    torch.testing.assert_close(e3, e, **TOL)


def test_all_padding_polyline_and_rows_are_finite_and_inert():
    model = tiny_model()
    vectors, vmask, pmask = scene_inputs(b=2, p=6)
    vmask = vmask.clone()
    vmask[0, 3] = False  # polyline 3 of row 0 becomes all padding while polyline_mask still says real
    e, _ = _encode(model, vectors, vmask, pmask)
    assert torch.isfinite(e).all()
    pooled = model.subgraph(vectors, vmask)
    assert torch.all(pooled[0, 3] == 0)


def test_rows_of_a_batch_are_independent():
    model = tiny_model()
    vectors, vmask, pmask = scene_inputs(b=2, p=6)
    e, c = _encode(model, vectors, vmask, pmask)
    p1 = int(pmask[1].sum())
    e1, c1 = _encode(model, vectors[1:, :p1], vmask[1:, :p1], pmask[1:, :p1])
    torch.testing.assert_close(e1, e[1:, :, :p1], **TOL)
    torch.testing.assert_close(c1, c[1:], **TOL)


def _score(model, stage, goals, gmask, e, pmask, c, prefixes, prefix_mask):
    with torch.no_grad():
        return model.score_goals(
            torch.tensor([stage]), goals, gmask, e[:, stage], pmask, c[:, stage], prefixes, prefix_mask
        )


def test_score_goals_ignores_padded_goals_prefixes_slots_and_polylines():
    model = tiny_model()
    vectors, vmask, pmask = scene_inputs()
    e, c = _encode(model, vectors, vmask, pmask)
    goals, gmask, prefixes, prefix_mask = goal_inputs(g_count=12, m=3)
    for stage in range(3):
        lp = _score(model, stage, goals, gmask, e, pmask, c, prefixes, prefix_mask)
        g2 = torch.cat([goals, torch.randn(2, 7, 2) * 1e3], 1)
        m2 = torch.cat([gmask, torch.zeros(2, 7, dtype=torch.bool)], 1)
        pre2 = torch.cat([prefixes, torch.randn(2, 4, 2, 2) * 1e3], 1)
        pm2 = torch.cat([prefix_mask, torch.rand(2, 4, 2) > 0.5], 1)
        lp2 = _score(model, stage, g2, m2, e, pmask, c, pre2, pm2)
        torch.testing.assert_close(lp2[:, :3, :12], lp, **TOL)
        junk = prefixes.clone()
        junk[~prefix_mask] = torch.randn(int((~prefix_mask).sum()), 2) * 1e3  # garbage in masked slots only
        torch.testing.assert_close(_score(model, stage, goals, gmask, e, pmask, c, junk, prefix_mask), lp, **TOL)
        e3, c3 = _encode(model, *_pad_polylines(vectors, vmask, pmask, extra=4))
        pm3 = torch.cat([pmask, torch.zeros(2, 4, dtype=torch.bool)], 1)
        torch.testing.assert_close(_score(model, stage, goals, gmask, e3, pm3, c3, prefixes, prefix_mask), lp, **TOL)


def test_prefix_slots_do_condition_the_scores():
    model = tiny_model()
    vectors, vmask, pmask = scene_inputs()
    e, c = _encode(model, vectors, vmask, pmask)
    goals, gmask, prefixes, _ = goal_inputs()
    on = torch.ones(2, 3, 2, dtype=torch.bool)
    lp = _score(model, 2, goals, gmask, e, pmask, c, prefixes, on)
    moved = prefixes.clone()
    moved[:, :, 1] += 10.0
    assert not torch.allclose(_score(model, 2, goals, gmask, e, pmask, c, moved, on), lp)


def test_complete_ignores_padded_goal_sets_and_polylines():
    model = tiny_model()
    vectors, vmask, pmask = scene_inputs()
    e, c = _encode(model, vectors, vmask, pmask)
    sets = torch.randn(2, 4, 3, 2) * 20
    s = model.config.coord_scale  # compare in the network's units (metres x 0.1), where float32 allows 1e-6
    with torch.no_grad():
        traj = model.complete(sets, e, pmask, c) * s
        more = torch.cat([sets, torch.randn(2, 3, 3, 2) * 1e3], 1)
        torch.testing.assert_close(model.complete(more, e, pmask, c)[:, :4] * s, traj, **TOL)
        e3, c3 = _encode(model, *_pad_polylines(vectors, vmask, pmask, extra=4))
        pm3 = torch.cat([pmask, torch.zeros(2, 4, dtype=torch.bool)], 1)
        torch.testing.assert_close(model.complete(sets, e3, pm3, c3) * s, traj, **TOL)
