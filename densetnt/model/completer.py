"""Trajectory completion from a goal set: a 2-layer MLP over the target context and the features of its goals."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from densetnt.model.layers import MLP


def interpolation_weights(horizon_steps: tuple[int, ...], future_steps: int) -> torch.Tensor:
    """(T, S) float32 weights w with w @ goals = the piecewise-linear path (0, 0) -> goal_0 -> ... -> goal_S-1.

    The current position (the origin) is step -1; goal s sits at step horizon_steps[s]; steps past the last goal
    continue the last segment.
    """
    knots = np.array([-1, *horizon_steps], dtype=np.float64)  # (S + 1,)
    w = np.zeros((future_steps, len(knots)))
    for t in range(future_steps):
        j = min(int(np.searchsorted(knots, t, side="right")) - 1, len(knots) - 2)
        u = (t - knots[j]) / (knots[j + 1] - knots[j])
        w[t, j], w[t, j + 1] = 1.0 - u, u
    return torch.from_numpy(w[:, 1:]).float()  # the origin's column multiplies (0, 0)


class Completer(nn.Module):
    """goal_sets (B, Z, S, 2), their features f, a (B, S, Z, H) (goal s in branch s, from the goal encoder),
    target_context (B, S, H) -> trajectories (B, Z, T, 2).

    The MLP input is [context of the S branches, (F_s, A_s) of goal s]; its output is an offset (scaled back to
    metres) from the piecewise-linear path through the goals.
    """

    def __init__(
        self, branches: int, hidden_size: int, horizon_steps: tuple[int, ...], future_steps: int, coord_scale: float
    ) -> None:
        super().__init__()
        self.coord_scale = coord_scale
        self.future_steps = future_steps
        self.register_buffer("path_weights", interpolation_weights(horizon_steps, future_steps), persistent=False)
        self.mlp = MLP(3 * branches * hidden_size, hidden_size)
        self.out = nn.Linear(hidden_size, 2 * future_steps)

    def forward(
        self,
        goal_sets: torch.Tensor,
        f: torch.Tensor,
        a: torch.Tensor,
        target_context: torch.Tensor,
    ) -> torch.Tensor:
        z = goal_sets.shape[1]
        goal_feat = torch.cat([f, a], dim=-1).transpose(1, 2).flatten(2)  # (B, Z, S * 2H)
        ctx = target_context.flatten(1).unsqueeze(1).expand(-1, z, -1)  # (B, Z, S * H)
        offset = self.out(self.mlp(torch.cat([ctx, goal_feat], dim=-1)))  # (B, Z, 2T)
        path = torch.einsum("ts,bzsc->bztc", self.path_weights, goal_sets)  # (B, Z, T, 2)
        return path + offset.unflatten(-1, (self.future_steps, 2)) / self.coord_scale
