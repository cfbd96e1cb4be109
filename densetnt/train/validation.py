"""Teacher-forced validation: the loss terms over a whole loader (exact means across batches and DDP ranks),
plus top-1 goal error per horizon and the teacher-forced trajectory's ADE/FDE."""

from __future__ import annotations

import torch
from torch.utils.data import DataLoader

from densetnt.model.densetnt import DenseTNT
from densetnt.train.config import LossConfig
from densetnt.train.distributed import DistInfo, all_reduce_sum
from densetnt.train.losses import completion_loss, goal_losses

PER_STAGE = ("goal_sum", "goal_n", "top1_err_sum")
SCALARS = ("comp_sum", "comp_n", "ade_sum", "ade_n", "fde_sum", "fde_n")


def batch_stats(log_probs: torch.Tensor, traj: torch.Tensor, batch, loss: LossConfig) -> dict[str, torch.Tensor]:
    """Sums and counts of one batch; (S,) for the per-stage keys, scalars otherwise."""
    goal_sum, goal_n = goal_losses(log_probs, batch.goals, batch.goal_mask, batch.true_goals, batch.true_goal_valid)
    comp_sum, comp_n = completion_loss(traj, batch.future, batch.future_valid, loss.smooth_l1_beta_m)
    best = log_probs.argmax(dim=-1)  # (B, S)
    picked = batch.goals.gather(1, best.unsqueeze(-1).expand(-1, -1, 2))  # (B, S, 2)
    w = batch.true_goal_valid.to(traj.dtype)
    top1 = ((picked - batch.true_goals).norm(dim=-1) * w).sum(0)  # (S,)
    err = (traj - batch.future).norm(dim=-1)  # (B, T)
    valid = batch.future_valid.to(traj.dtype)
    last = batch.future_valid.shape[1] - 1
    return {
        "goal_sum": goal_sum,
        "goal_n": goal_n,
        "comp_sum": comp_sum,
        "comp_n": comp_n,
        "top1_err_sum": top1,
        "ade_sum": (err * valid).sum(),
        "ade_n": valid.sum(),
        "fde_sum": (err[:, last] * valid[:, last]).sum(),
        "fde_n": valid[:, last].sum(),
    }


@torch.no_grad()
def validate(
    model: DenseTNT, loader: DataLoader, loss: LossConfig, horizons_s: tuple[float, ...], info: DistInfo
) -> dict[str, float]:
    """``val_loss`` (same weighting as training), per-stage ``val_goal_loss@3s``..., ``val_completion_loss``,
    ``val_goal_err_m@3s``... (distance from the top-1 candidate to the true position, teacher-forced prefixes),
    ``val_tf_ade_m``, ``val_tf_fde_m`` (trajectory completed from the true goals)."""
    was_training = model.training
    model.eval()
    zeros = lambda *shape: torch.zeros(shape, dtype=torch.float64, device=info.device)  # noqa: E731
    total = {**{k: zeros(len(horizons_s)) for k in PER_STAGE}, **{k: zeros() for k in SCALARS}}
    for batch in loader:  # a rank with no batch still joins the all-reduce below
        batch = batch.to(info.device)
        lp, traj, *_ = model(*batch.model_inputs())  # a goal_route model's route CE is not in val_loss
        for k, v in batch_stats(lp, traj, batch, loss).items():
            total[k] += v.double()
    model.train(was_training)
    s = {k: all_reduce_sum(v, info).cpu() for k, v in total.items()}
    if float(s["goal_n"].sum() + s["comp_n"]) == 0:
        return {}
    goal = s["goal_sum"] / s["goal_n"].clamp(min=1)
    comp = s["comp_sum"] / s["comp_n"].clamp(min=1)
    out = {
        "val_loss": float(loss.goal_weight * goal.sum() + loss.completion_weight * comp),
        "val_completion_loss": float(comp),
    }
    for i, h in enumerate(horizons_s):
        n = float(s["goal_n"][i])
        out[f"val_goal_loss@{h:g}s"] = float(goal[i]) if n else float("nan")
        out[f"val_goal_err_m@{h:g}s"] = float(s["top1_err_sum"][i]) / n if n else float("nan")
    out["val_tf_ade_m"] = float(s["ade_sum"] / s["ade_n"].clamp(min=1))
    out["val_tf_fde_m"] = float(s["fde_sum"] / s["fde_n"].clamp(min=1))
    return out
