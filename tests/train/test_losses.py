"""Losses against hand-computed values."""

from __future__ import annotations

import math

import torch

from densetnt.train.losses import completion_loss, goal_losses, nearest_candidate


def test_nearest_candidate_skips_padding():
    goals = torch.tensor([[[0.0, 0.0], [10.0, 0.0], [4.0, 0.0]]])
    mask = torch.tensor([[True, True, False]])
    idx = nearest_candidate(goals, mask, torch.tensor([[[4.0, 0.0], [8.0, 1.0]]]))
    assert idx.tolist() == [[0, 1]]  # (4, 0) is padding, so 4 m -> candidate 0 (4 m) over 1 (6 m)


def test_goal_cross_entropy_and_skipped_stage():
    goals = torch.tensor([[[0.0, 0.0], [10.0, 0.0]], [[0.0, 0.0], [10.0, 0.0]]])
    mask = torch.ones(2, 2, dtype=torch.bool)
    p = torch.tensor([0.2, 0.8])
    lp = torch.log(p).expand(2, 3, 2)
    true = torch.tensor([[[1.0, 0.0], [9.0, 0.0], [9.0, 0.0]], [[9.0, 0.0], [9.0, 0.0], [1.0, 0.0]]])
    valid = torch.tensor([[True, True, False], [True, True, True]])
    total, count = goal_losses(lp, goals, mask, true, valid)
    assert count.tolist() == [2.0, 2.0, 1.0]
    expected = [-math.log(0.2) - math.log(0.8), -2 * math.log(0.8), -math.log(0.2)]
    torch.testing.assert_close(total, torch.tensor(expected))


def test_completion_loss_counts_valid_steps_only():
    future = torch.zeros(1, 4, 2)
    traj = torch.full((1, 4, 2), 0.5)
    traj[0, 3] = 100.0  # invalid step: ignored however wrong
    valid = torch.tensor([[True, True, True, False]])
    total, n = completion_loss(traj, future, valid, beta_m=1.0)
    assert float(n) == 3.0
    torch.testing.assert_close(total, torch.tensor(3 * 2 * 0.5 * 0.5**2))  # smooth-L1 0.5 x^2 / beta below beta
