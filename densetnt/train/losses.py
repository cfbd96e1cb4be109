"""DenseTNT losses: cross-entropy per goal stage against the candidate nearest the true position, and
smooth-L1 over the valid future steps of the teacher-forced trajectory."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.nn import functional as F

from densetnt.train.config import LossConfig


@dataclass
class LossOutput:
    """total: scalar to backpropagate; goal: (S,) per-stage CE (mean over the targets whose horizon step is
    valid, 0 where none is); completion: scalar; counts for exact averaging across batches and ranks."""

    total: torch.Tensor
    goal: torch.Tensor
    completion: torch.Tensor
    goal_count: torch.Tensor
    completion_count: torch.Tensor


def nearest_candidate(goals: torch.Tensor, goal_mask: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
    """goals (B, G, 2), goal_mask (B, G), points (B, S, 2) -> (B, S) int64 index of the nearest real candidate."""
    d2 = ((goals.unsqueeze(1) - points.unsqueeze(2)) ** 2).sum(-1)  # (B, S, G)
    return d2.masked_fill(~goal_mask.unsqueeze(1), float("inf")).argmin(dim=-1)


def goal_losses(
    log_probs: torch.Tensor,
    goals: torch.Tensor,
    goal_mask: torch.Tensor,
    true_goals: torch.Tensor,
    true_goal_valid: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-stage summed CE (S,) over the targets whose horizon step is valid, and their counts (S,)."""
    target = nearest_candidate(goals, goal_mask, true_goals)  # (B, S)
    nll = -log_probs.gather(-1, target.unsqueeze(-1)).squeeze(-1)  # (B, S)
    w = true_goal_valid.to(nll.dtype)
    return (nll * w).sum(0), w.sum(0)


def completion_loss(
    traj: torch.Tensor, future: torch.Tensor, future_valid: torch.Tensor, beta_m: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """Smooth-L1 summed over x, y and the valid steps, summed over targets; and the number of valid steps."""
    per_step = F.smooth_l1_loss(traj, future, reduction="none", beta=beta_m).sum(-1)  # (B, T)
    w = future_valid.to(per_step.dtype)
    return (per_step * w).sum(), w.sum()


def densetnt_loss(
    log_probs: torch.Tensor, traj: torch.Tensor, batch, cfg: LossConfig, route_nll: torch.Tensor | None = None
) -> LossOutput:
    """log_probs (B, S, G), traj (B, T, 2) (and a ``goal_route`` model's route_nll (B, S)) from
    :meth:`DenseTNT.forward`; batch a :class:`~densetnt.train.data.Batch`.

    total = goal_weight * sum_s mean CE_s + completion_weight * mean smooth-L1 per valid step (+ route_weight *
    sum_s mean route CE_s over the same targets as the goal CE).
    """
    goal_sum, goal_n = goal_losses(log_probs, batch.goals, batch.goal_mask, batch.true_goals, batch.true_goal_valid)
    comp_sum, comp_n = completion_loss(traj, batch.future, batch.future_valid, cfg.smooth_l1_beta_m)
    goal = goal_sum / goal_n.clamp(min=1.0)  # (S,)
    completion = comp_sum / comp_n.clamp(min=1.0)
    total = cfg.goal_weight * goal.sum() + cfg.completion_weight * completion
    if route_nll is not None:
        w = batch.true_goal_valid.to(route_nll.dtype)
        total = total + cfg.route_weight * ((route_nll * w).sum(0) / goal_n.clamp(min=1.0)).sum()
    return LossOutput(total, goal.detach(), completion.detach(), goal_n, comp_n)
