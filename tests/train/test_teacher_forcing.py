"""Teacher forcing wiring: the true earlier goals condition the later stages, the completer gets the true goals."""

from __future__ import annotations

import dataclasses

import torch

from densetnt.model import DenseTNT
from densetnt.train.losses import densetnt_loss
from tests.train.batches import road_batch


def _forward(model, batch):
    with torch.no_grad():
        return model(*batch.model_inputs())


def _with(batch, true_goals=None, valid=None):
    return dataclasses.replace(
        batch,
        true_goals=batch.true_goals if true_goals is None else true_goals,
        true_goal_valid=batch.true_goal_valid if valid is None else valid,
    )


def test_true_3s_goal_conditions_the_5s_and_8s_stages_only():
    batch, cfg = road_batch()
    torch.manual_seed(0)
    model = DenseTNT(cfg.model).eval()
    lp, _ = _forward(model, batch)
    moved = batch.true_goals.clone()
    moved[:, 0] += torch.tensor([6.0, -4.0])
    lp2, traj2 = _forward(model, _with(batch, moved))
    torch.testing.assert_close(lp2[:, 0], lp[:, 0])
    assert not torch.allclose(lp2[:, 1], lp[:, 1]) and not torch.allclose(lp2[:, 2], lp[:, 2])
    loss = densetnt_loss(lp, torch.zeros_like(traj2), batch, cfg.loss).goal
    loss2 = densetnt_loss(lp2, torch.zeros_like(traj2), batch, cfg.loss).goal
    assert loss2[0] == loss[0] and loss2[1] != loss[1]


def test_true_5s_goal_conditions_the_8s_stage_only():
    batch, cfg = road_batch()
    torch.manual_seed(0)
    model = DenseTNT(cfg.model).eval()
    lp, _ = _forward(model, batch)
    moved = batch.true_goals.clone()
    moved[:, 1] += 5.0
    lp2, _ = _forward(model, _with(batch, moved))
    torch.testing.assert_close(lp2[:, :2], lp[:, :2])
    assert not torch.allclose(lp2[:, 2], lp[:, 2])


def test_an_invalid_true_goal_is_a_masked_prefix_slot():
    batch, cfg = road_batch()
    torch.manual_seed(0)
    model = DenseTNT(cfg.model).eval()
    valid = batch.true_goal_valid.clone()
    valid[:, 0] = False
    lp, _ = _forward(model, _with(batch, valid=valid))
    moved = batch.true_goals.clone()
    moved[:, 0] += 7.0  # the slot is masked, so where the (filled-in) 3 s goal sits must not matter to stage 1
    lp2, _ = _forward(model, _with(batch, moved, valid))
    torch.testing.assert_close(lp2[:, 1], lp[:, 1])


def test_completer_gets_the_true_goals():
    batch, cfg = road_batch()
    torch.manual_seed(0)
    model = DenseTNT(cfg.model).eval()
    seen = []
    real = model.complete
    model.complete = lambda goal_sets, *a: seen.append(goal_sets) or real(goal_sets, *a)
    _, traj = _forward(model, batch)
    assert torch.equal(seen[0], batch.true_goals[:, None])
    moved = batch.true_goals.clone()
    moved[:, 2] += 10.0
    _, traj2 = _forward(model, _with(batch, moved))
    assert not torch.allclose(traj2, traj)
