"""One batch, many Adam steps: every loss term must fall far below its start (the model can learn)."""

from __future__ import annotations

import torch

from densetnt.model import DenseTNT
from densetnt.train.losses import densetnt_loss
from tests.train.batches import road_batch


def test_one_batch_overfits():
    batch, cfg = road_batch(hidden=32)  # 4 targets, ~1200 candidates each: a uniform guess costs ln(1200) = 7.1
    torch.manual_seed(0)
    model = DenseTNT(cfg.model)
    opt = torch.optim.Adam(model.parameters(), lr=1.5e-3)
    first = None
    for step in range(240):
        lp, traj = model(*batch.model_inputs())
        out = densetnt_loss(lp, traj, batch, cfg.loss)
        if first is None:
            first = (float(out.total.detach()), out.goal.clone(), float(out.completion))
        opt.zero_grad()
        out.total.backward()
        opt.step()
        if step == 100:
            opt.param_groups[0]["lr"] *= 0.3
    total0, goal0, comp0 = first
    assert float(out.total.detach()) < total0 / 3.5
    assert torch.all(out.goal < goal0 / 2.2)
    assert float(out.completion) < comp0 / 100
    with torch.no_grad():
        lp, _ = model(*batch.model_inputs())
    picked = batch.goals.gather(1, lp.argmax(-1).unsqueeze(-1).expand(-1, -1, 2))  # (B, S, 2) top-1 candidates
    top1_err_m = (picked - batch.true_goals).norm(dim=-1)  # (B, S)
    # the argmax candidate is near the true position at every horizon for most targets (one fast target's 5 s
    # goal, twice as far as the others', is sometimes still being learnt after these steps)
    assert torch.all(top1_err_m.median(dim=0).values < 3.0), top1_err_m
    assert float((top1_err_m < 3.0).float().mean()) >= 0.75, top1_err_m
