"""Where the target is heading, per map element (``model.goal_route: element``).

The shared goal context gives a cell the map within 12 m of it and no target; the target enters a cell's score
through the scorer's MLP, from its position and the target's own context. A cell 100 m ahead is then scored with
nothing that links it to the target's road (docs/decisions.md, "The scene model's far misses"). Here the target
scores every map element of its submap at once, at any distance: logit_p = w . ReLU(W_e e_p + W_x pose_p +
W_c c + b), from the element's scene feature e_p, its pose in the target frame and the target's context c, a
softmax over the real map elements, trained against the elements around the true goal of that horizon
(:func:`element_targets`) on the encoder's features as they are (detached: the route's loss moves this head only,
so the goal scores lose nothing to it). A candidate g reads that distribution through a Gaussian of ``SIGMA_M``
around it: r(g) = log sum_p softmax_p(-|g - m_p|^2 / 2 sigma^2) p_p, with m_p the element's centre, so the scorer learns
how likely the target is to end near g's road whatever the distance. Everything is per target: one (P, H)
pass and a (G, P) product per scorer call. With ``lanes`` (``goal_route: lane``) the element's relation to the
target's lane over the lane graph (routes (P, R), :mod:`densetnt_rt.vectorise.lane_route`) enters its hidden
layer too, through weights that start at zero (a warm start from an ``element`` model scores as before): what
the element features, which see 50 m of map, cannot say about a road 100 m ahead.
"""

from __future__ import annotations

import torch
from torch import nn

from densetnt.model.attention import MASKED_LOGIT
from densetnt.model.branch import BranchLinear
from densetnt_rt.vectorise.lane_route import NUM_ROUTE_FEATURES

SIGMA_M = 3.0  # width of the candidate's and the true goal's kernel over element centres
MASK = -1.0e4  # logit of an element that is not a real map element (exp underflows, no inf - inf)
FLOOR = -30.0  # r(g) below this is clamped (an element distribution far from any real element)
TINY = 1.0e-30  # floor of the summed probability in read_at (log -69, under FLOOR)
SCALE = 1.0  # r(g) enters the scorer as SCALE * r (Adam moves the zero-started W_r by ~lr per step: r stays O(10))


class GoalRoute(nn.Module):
    """Per-branch element distribution of a target and its reading at the candidates."""

    def __init__(self, branches: int, hidden_size: int, coord_scale: float, lanes: bool = False) -> None:
        super().__init__()
        self.hidden_size, self.coord_scale = hidden_size, coord_scale
        self.element = BranchLinear(branches, hidden_size, hidden_size)
        self.pose = BranchLinear(branches, 4, hidden_size, bias=False)
        self.target = BranchLinear(branches, hidden_size, hidden_size, bias=False)
        self.out = BranchLinear(branches, hidden_size, 1)
        self.lane = None
        if lanes:
            self.lane = BranchLinear(branches, NUM_ROUTE_FEATURES, hidden_size, bias=False)
            nn.init.zeros_(self.lane.weight)

    def element_log_probs(
        self,
        stage: torch.Tensor,
        elements: torch.Tensor,
        element_mask: torch.Tensor,
        target_context: torch.Tensor,
        routes: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """elements (B, P, H + 4) of branch ``stage`` (poses in the target frame), element_mask (B, P) the real
        map elements, target_context (B, H), routes (B, P, R) (a ``lanes`` head's) -> (B, P) log-probabilities
        over the real ones (MASK-level elsewhere)."""
        # detached: the route's own loss trains this head, never the encoder the goal scores share
        e, pose = elements[..., : self.hidden_size].detach(), elements[..., self.hidden_size :]
        target_context = target_context.detach()
        pf = torch.cat([pose[..., :2] * self.coord_scale, pose[..., 2:4]], -1)  # (B, P, 4)
        hidden = self.element.select(e, stage) + self.pose.select(pf, stage)
        hidden = hidden + self.target.select(target_context, stage).unsqueeze(1)
        if self.lane is not None:
            if routes is None:
                raise ValueError("a goal_route=lane head reads the elements' lane route features")
            hidden = hidden + self.lane.select(routes, stage)
        logits = self.out.select(torch.relu(hidden), stage).squeeze(-1)  # (B, P)
        return torch.log_softmax(logits.masked_fill(~element_mask, MASK), -1)

    def feature(
        self,
        stage: torch.Tensor,
        goals: torch.Tensor,
        elements: torch.Tensor,
        element_mask: torch.Tensor,
        target_context: torch.Tensor,
        routes: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """goals (B, G, 2) in the target frame -> (B, G, 1): SCALE * max(r(g), FLOOR)."""
        lp = self.element_log_probs(stage, elements, element_mask, target_context, routes)  # (B, P)
        r = read_at(goals, elements[..., self.hidden_size : self.hidden_size + 2], element_mask, lp)
        return (torch.clamp(r, min=FLOOR) * SCALE).unsqueeze(-1)


def read_at(
    points: torch.Tensor, centres: torch.Tensor, element_mask: torch.Tensor, log_probs: torch.Tensor
) -> torch.Tensor:
    """points (B, N, 2), element centres (B, P, 2) in one frame, element_mask (B, P), log_probs (B, P) ->
    (B, N) r = log sum_p softmax_p(-|x - m_p|^2 / 2 SIGMA_M^2) exp(log_probs_p) over the real elements, or
    log(TINY) where that is below it (FLOOR clamps it later) or there is no real element.

    The value of ``logsumexp(kernel_log_weights(...) + log_probs)`` (to float rounding) as one softmax of
    :func:`kernel_logits` and one (N, P) @ (P, 1) product that sums the kernel's weights times the probabilities.
    onnxruntime's ReduceLogSumExp and the masked log-softmax of the direct form took ~70 % of a route model's
    context scorer (docs/decisions.md, "The route head's reading in two products")."""
    weights = torch.softmax(kernel_logits(points, centres, element_mask), -1)  # (B, N, P); padded elements 0
    probs = torch.exp(log_probs) * element_mask.to(points.dtype)  # (B, P)
    mass = torch.matmul(weights, probs.unsqueeze(-1)).squeeze(-1)  # (B, N); 0 where no element is real
    return torch.log(torch.clamp(mass, min=TINY))


def kernel_logits(points: torch.Tensor, centres: torch.Tensor, element_mask: torch.Tensor) -> torch.Tensor:
    """points (B, N, 2), element centres (B, P, 2) in one frame, element_mask (B, P) -> (B, N, P) the kernel's
    logits -(|x - m_p|^2 - |x|^2) / 2 SIGMA_M^2 (the point's own |x|^2 dropped: a softmax over p cancels it),
    MASKED_LOGIT-level at padded elements, in one (N, 3) @ (3, P) product (no (B, N, P, 2) difference)."""
    inv = 1.0 / (SIGMA_M * SIGMA_M)
    bias = torch.where(element_mask, 0.0, MASKED_LOGIT) - (0.5 * inv) * (centres * centres).sum(-1)  # (B, P)
    keys = torch.cat([centres * inv, bias.unsqueeze(-1)], -1)  # (B, P, 3)
    queries = torch.cat([points, torch.ones_like(points[..., :1])], -1)  # (B, N, 3)
    return torch.matmul(queries, keys.transpose(1, 2))


def kernel_log_weights(points: torch.Tensor, centres: torch.Tensor, element_mask: torch.Tensor) -> torch.Tensor:
    """points (B, N, 2), element centres (B, P, 2) in one frame, element_mask (B, P) -> (B, N, P) the log of
    softmax_p(-|x - m_p|^2 / 2 SIGMA_M^2) over the real elements."""
    return torch.log_softmax(kernel_logits(points, centres, element_mask), -1)


def element_targets(true_goals: torch.Tensor, centres: torch.Tensor, element_mask: torch.Tensor) -> torch.Tensor:
    """true_goals (B, S, 2), element centres (B, P, 2), element_mask (B, P) -> (B, S, P) the training target of
    each horizon's element distribution: the same kernel around the true goal."""
    return torch.exp(kernel_log_weights(true_goals, centres, element_mask))
