"""The training loop: single process or DDP (one instance per rank), gradient accumulation, exact resume,
per-epoch validation, atomic checkpoints, JSON-lines log, a progress bar with loss / lr / samples per second,
and the loss-curve PNG at the end."""

from __future__ import annotations

import contextlib
import os
import signal
import time
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DistributedSampler

from densetnt.model.densetnt import DenseTNT
from densetnt.train.checkpoint import BEST, LAST, load_checkpoint, save_checkpoint, set_rng_state
from densetnt.train.config import TrainConfig, save_config
from densetnt.train.data import Batch, ShardSampler, make_loader
from densetnt.train.datasets import build_datasets, validation_scenes
from densetnt.train.distributed import DistInfo, all_reduce_sum, barrier, wrap_model
from densetnt.train.evaluation import evaluate_scenes
from densetnt.train.logger import RunLogger, plot_loss_curve
from densetnt.train.losses import LossOutput, densetnt_loss
from densetnt.train.typed import build
from densetnt.train.validation import validate
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.progress import Progress

# fault injection for the resume test: the process SIGKILLs itself right after this optimizer step (unset: never)
KILL_AT_STEP_ENV = "DENSETNT_FAULT_KILL_AT_STEP"


def make_optimizer(model: torch.nn.Module, cfg: TrainConfig) -> torch.optim.Optimizer:
    o = cfg.optim
    if o.name == "sgd":
        return torch.optim.SGD(model.parameters(), lr=o.lr, momentum=o.momentum, weight_decay=o.weight_decay)
    return torch.optim.Adam(model.parameters(), lr=o.lr, weight_decay=o.weight_decay)


def initial_state(path: str | Path) -> dict[str, torch.Tensor]:
    """The model state dict of a checkpoint (``.pt``) or of a bundle's ``weights.npz``."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path) as z:
            return {k: torch.from_numpy(z[k].copy()) for k in z.files}
    return load_checkpoint(path)["model"]


class Trainer:
    def __init__(self, cfg: TrainConfig, info: DistInfo, resume: bool = False) -> None:
        self.cfg, self.info, self.out = cfg, info, Path(cfg.out_dir)
        torch.manual_seed(cfg.seed)
        self.model = DenseTNT(cfg.model).to(info.device)
        self.optimizer = make_optimizer(self.model, cfg)
        self.scheduler = torch.optim.lr_scheduler.StepLR(self.optimizer, cfg.optim.lr_step_epochs, cfg.optim.lr_gamma)
        self.epoch, self.step, self.best = 0, 0, float("inf")
        self.kill_at_step = int(os.environ.get(KILL_AT_STEP_ENV) or 0)
        if resume:
            self._resume()
        elif cfg.init_weights:
            self.model.load_state_dict(initial_state(cfg.init_weights))
        self.net = wrap_model(self.model, info)
        self.train_set, self.val_set = build_datasets(cfg, info)
        self.micro, self.accum = cfg.per_rank_batch(info.world_size)
        self.sampler = DistributedSampler(
            self.train_set, num_replicas=info.world_size, rank=info.rank, shuffle=True, seed=cfg.seed
        )
        pin = info.device.type == "cuda"
        self.loader = make_loader(self.train_set, self.micro, self.sampler, cfg.data.num_workers, pin)
        self.val_loader = None
        if self.val_set is not None:
            shard = ShardSampler(len(self.val_set), info.rank, info.world_size)
            self.val_loader = make_loader(self.val_set, self.micro, shard, cfg.data.num_workers, pin)
        self.logger = RunLogger(self.out, cfg.tensorboard, fresh=not resume) if info.is_main else None

    def _resume(self) -> None:
        doc = load_checkpoint(self.out / LAST, map_location=self.info.device)
        self.model.load_state_dict(doc["model"])
        self.optimizer.load_state_dict(doc["optimizer"])
        self.scheduler.load_state_dict(doc["scheduler"])
        self.epoch, self.step = int(doc["epoch"]), int(doc["step"])
        self.best = float(doc["metrics"].get("best_val_loss", float("inf")))
        set_rng_state(doc["rng"])

    def fit(self) -> dict[str, float]:
        """Train from ``self.epoch`` to ``cfg.epochs``; returns the last epoch's record."""
        if self.info.is_main:
            save_config(self.cfg, self.out / "config.yaml")
        record: dict[str, float] = {}
        while self.epoch < self.cfg.epochs:
            record = self.run_epoch()
        if self.logger is not None:
            self.logger.close()
            plot_loss_curve(self.logger.path, self.out / "loss.png")
        return record

    def run_epoch(self) -> dict[str, float]:
        cfg = self.cfg
        self.sampler.set_epoch(self.epoch)
        lr = self.optimizer.param_groups[0]["lr"]
        train_loss, seconds, samples = self._train_epoch()
        self.scheduler.step()
        self.epoch += 1
        record = {
            "epoch": self.epoch,
            "lr": lr,
            "train_loss": train_loss,
            "epoch_s": seconds,
            "samples_per_s": samples / max(seconds, 1e-9),
        }
        if self.val_loader is not None:
            record.update(validate(self.model, self.val_loader, cfg.loss, cfg.model.horizons_s, self.info))
        if self.info.is_main:
            record.update(self._pipeline_metrics())
            val = record.get("val_loss", train_loss)
            improved = val < self.best
            self.best = min(self.best, val)
            record["best_val_loss"] = self.best
            args = (cfg, self.model, self.optimizer, self.scheduler, self.epoch, self.step, record)
            save_checkpoint(self.out / LAST, *args)
            if improved:
                save_checkpoint(self.out / BEST, *args)
            self.logger.log("epoch", self.step, **record)
        barrier(self.info)
        return record

    def _pipeline_metrics(self) -> dict[str, float]:
        """minADE / minFDE / MR / mAP of the runtime pipeline on the first validation scenes (main rank)."""
        scenes = validation_scenes(self.cfg)
        if not scenes:
            return {}
        row, n = evaluate_scenes(
            self.model, scenes, self.cfg.data, build(DecodeConfig, self.cfg.decode, "decode"), self.info.device
        )
        self.model.train()
        return {"val_targets_decoded": n, **{f"val_{k}": v for k, v in row.items()}}

    def micro_step(self, batch: Batch, sync: bool) -> LossOutput:
        """Forward + backward of one micro-batch (loss scaled by 1/accum); DDP syncs gradients only on ``sync``."""
        ctx = self.net.no_sync() if (self.info.enabled and not sync) else contextlib.nullcontext()
        with ctx:
            lp, traj = self.net(*batch.model_inputs())
            out = densetnt_loss(lp, traj, batch, self.cfg.loss)
            (out.total / self.accum).backward()
        return out

    def optimizer_step(self) -> None:
        if self.cfg.optim.grad_clip_norm > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.cfg.optim.grad_clip_norm)
        self.optimizer.step()
        self.optimizer.zero_grad(set_to_none=True)
        self.step += 1
        if self.step == self.kill_at_step:
            os.kill(os.getpid(), signal.SIGKILL)

    def _train_epoch(self) -> tuple[float, float, int]:
        """One pass over this rank's shard; returns (mean loss over all ranks, seconds, samples of all ranks)."""
        self.model.train()
        self.optimizer.zero_grad(set_to_none=True)
        info, cfg, n_micro = self.info, self.cfg, len(self.loader)
        bar = Progress(
            [],
            f"epoch {self.epoch + 1}/{cfg.epochs}",
            total=len(self.sampler) * info.world_size,
            unit="samples",
            silent=not info.is_main,
        )
        start = window_start = time.perf_counter()
        window: list[LossOutput] = []
        loss_sum, local_n, window_n = 0.0, 0, 0
        for i, batch in enumerate(self.loader):
            sync = (i + 1) % self.accum == 0 or i + 1 == n_micro
            out = self.micro_step(batch.to(info.device), sync)
            loss_sum += float(out.total.detach()) * batch.size
            local_n += batch.size
            window_n += batch.size * info.world_size  # DistributedSampler gives every rank as many samples
            window.append(out)
            bar.note = f"loss {float(out.total.detach()):.3f} lr {self.optimizer.param_groups[0]['lr']:.2e}"
            bar.advance(batch.size * info.world_size)
            if sync:
                self.optimizer_step()
                if self.step % cfg.log_every_steps == 0:
                    now = time.perf_counter()
                    self._log_window(window, window_n / max(now - window_start, 1e-9))
                    window, window_n, window_start = [], 0, now
        bar.close()
        seconds = time.perf_counter() - start
        total = all_reduce_sum(torch.tensor([loss_sum, float(local_n)], dtype=torch.float64, device=info.device), info)
        return float(total[0] / total[1].clamp(min=1)), seconds, int(total[1])

    def _log_window(self, window: list[LossOutput], samples_per_s: float) -> None:
        if self.logger is None or not window:
            return
        goal = torch.stack([o.goal for o in window]).mean(0).tolist()
        record = {
            "epoch": self.epoch,
            "loss": sum(float(o.total.detach()) for o in window) / len(window),
            "completion_loss": sum(float(o.completion) for o in window) / len(window),
            "lr": self.optimizer.param_groups[0]["lr"],
            "samples_per_s": samples_per_s,
        }
        record.update({f"goal_loss@{h:g}s": g for h, g in zip(self.cfg.model.horizons_s, goal)})
        self.logger.log("train", self.step, **record)
