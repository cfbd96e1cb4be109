"""The training loop: single process or DDP (one instance per rank), gradient accumulation, bf16 autocast,
per-epoch validation, atomic checkpoints at epoch ends and every N steps with exact mid-epoch resume, a step
limit, a JSON-lines log with the data loader's share of step time, a progress bar with loss / lr / samples per
second, and the loss-curve PNG at the end."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import time
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DistributedSampler, IterableDataset

from densetnt.model.densetnt import DenseTNT
from densetnt.model.goal_context import bump_state
from densetnt.train.checkpoint import BEST, LAST, load_checkpoint, rng_state, save_checkpoint, set_rng_state
from densetnt.train.config import TrainConfig, save_config
from densetnt.train.data import Batch, ShardSampler, make_loader
from densetnt.train.datasets import build_datasets, validation_scenes
from densetnt.train.distributed import DistInfo, all_reduce_sum, all_true, barrier, gather_objects, wrap_model
from densetnt.train.evaluation import evaluate_scenes
from densetnt.train.logger import RunLogger, plot_loss_curve
from densetnt.train.losses import LossOutput, densetnt_loss
from densetnt.train.typed import build
from densetnt.train.validation import validate
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.progress import Progress

# fault injection for the resume test: the process SIGKILLs itself right after this optimizer step (unset: never)
KILL_AT_STEP_ENV = "DENSETNT_FAULT_KILL_AT_STEP"


ROUTE_PARAMS = ("route.", "scorer.route_in.")  # a goal_route model's own weights (optim.route_lr_factor)


def make_optimizer(model: torch.nn.Module, cfg: TrainConfig) -> torch.optim.Optimizer:
    o = cfg.optim
    params = _param_groups(model, o.lr * o.route_lr_factor)
    if o.name == "sgd":
        return torch.optim.SGD(params, lr=o.lr, momentum=o.momentum, weight_decay=o.weight_decay)
    return torch.optim.Adam(params, lr=o.lr, weight_decay=o.weight_decay)


def _param_groups(model: torch.nn.Module, route_lr: float) -> list[dict]:
    """One group of every weight, or (a ``goal_route`` model) two: the rest at the optimiser's rate, the route's
    own weights at ``route_lr``."""
    route = [p for n, p in model.named_parameters() if n.startswith(ROUTE_PARAMS)]
    if not route:
        return [{"params": list(model.parameters())}]
    rest = [p for n, p in model.named_parameters() if not n.startswith(ROUTE_PARAMS)]
    return [{"params": rest}, {"params": route, "lr": route_lr}]


def initial_state(path: str | Path) -> dict[str, torch.Tensor]:
    """The model state dict of a checkpoint (``.pt``) or of a bundle's ``weights.npz``."""
    return initial_weights(path)[0]


def initial_weights(path: str | Path) -> tuple[dict[str, torch.Tensor], str]:
    """:func:`initial_state` and the ``goal_bump`` of the model it came from: the checkpoint's config, or the
    model.json beside a bundle's weights.npz ("softplus", the only kind before the option, when neither says)."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path) as z:
            state = {k: torch.from_numpy(z[k].copy()) for k in z.files}
        manifest = path.with_name("model.json")
        model = json.loads(manifest.read_text()).get("model", {}) if manifest.is_file() else {}
        return state, model.get("goal_bump", "softplus")
    ck = load_checkpoint(path)
    return ck["model"], (ck.get("config") or {}).get("model", {}).get("goal_bump", "softplus")


def load_initial(model: torch.nn.Module, state: dict[str, torch.Tensor], source: str | Path) -> None:
    """Start ``model`` from ``state``: every tensor when the architectures match; otherwise (a warm start across
    encoders, e.g. a target-frame pack into a scene model) the tensors whose name and shape match, printing
    which were new. Fewer than half of the model's tensors matching is an error (a different model)."""
    own = model.state_dict()
    if own.keys() == state.keys() and all(own[k].shape == state[k].shape for k in own):
        model.load_state_dict(state)
        return
    same = {k: v for k, v in state.items() if k in own and own[k].shape == v.shape}
    if 2 * len(same) < len(own):
        raise ValueError(f"{source}: only {len(same)} of the model's {len(own)} tensors match: a different model")
    model.load_state_dict(same, strict=False)
    new = sorted(k for k in own if k not in same)
    print(f"warm start from {source}: {len(same)} of {len(own)} tensors; new: {', '.join(new)}", flush=True)


def check_shards(inputs: int, world_size: int, workers: int, where: str | None) -> None:
    """A stream needs an input file for every shard (rank x DataLoader worker): an epoch ends for all ranks when
    the first shard runs dry, so an empty shard would end every epoch at once."""
    shards = world_size * max(1, workers)
    if inputs < shards:
        raise ValueError(
            f"{where}: {inputs} input files for {world_size} ranks x {max(1, workers)} workers = {shards} shards; "
            "every shard needs at least one file (fewer --workers, or more, smaller files)"
        )


class Trainer:
    def __init__(self, cfg: TrainConfig, info: DistInfo, resume: bool = False) -> None:
        self.cfg, self.info, self.out = cfg, info, Path(cfg.out_dir)
        torch.manual_seed(cfg.seed)
        self.model = DenseTNT(cfg.model).to(info.device)
        self.optimizer = make_optimizer(self.model, cfg)
        self.scheduler = torch.optim.lr_scheduler.StepLR(self.optimizer, cfg.optim.lr_step_epochs, cfg.optim.lr_gamma)
        self.epoch, self.step, self.best = 0, 0, float("inf")
        self.kill_at_step = int(os.environ.get(KILL_AT_STEP_ENV) or 0)
        self.rank_state: dict | None = None  # this rank's mid-epoch state when resuming inside an epoch
        self.stopped = False  # max_steps reached
        if resume:
            self._resume()
        elif cfg.init_weights:
            state, bump = initial_weights(cfg.init_weights)
            state = bump_state(state, bump, cfg.model.goal_bump, str(cfg.init_weights))
            load_initial(self.model, state, cfg.init_weights)
        self.net = wrap_model(self.model, info)
        self.train_set, self.val_set = build_datasets(cfg, info)
        self.streaming = isinstance(self.train_set, IterableDataset)
        if self.streaming:
            check_shards(len(self.train_set.inputs), info.world_size, cfg.data.num_workers, cfg.data.train_dir)
        self.micro, self.accum = cfg.per_rank_batch(info.world_size)
        self.sampler = None
        if not self.streaming:
            self.sampler = DistributedSampler(
                self.train_set, num_replicas=info.world_size, rank=info.rank, shuffle=True, seed=cfg.seed
            )
        pin = info.device.type == "cuda"
        workers = cfg.data.num_workers
        self.loader = make_loader(self.train_set, self.micro, self.sampler, workers, pin, stateful=True)
        self.val_loader = None
        if self.val_set is not None:
            shard = (
                None
                if isinstance(self.val_set, IterableDataset)
                else ShardSampler(len(self.val_set), info.rank, info.world_size)
            )
            self.val_loader = make_loader(self.val_set, self.micro, shard, workers, pin)
        self.logger = RunLogger(self.out, cfg.tensorboard, fresh=not resume) if info.is_main else None

    def _resume(self) -> None:
        doc = load_checkpoint(self.out / LAST, map_location=self.info.device)
        self.model.load_state_dict(doc["model"])
        self.optimizer.load_state_dict(doc["optimizer"])
        self.scheduler.load_state_dict(doc["scheduler"])
        self.epoch, self.step = int(doc["epoch"]), int(doc["step"])
        self.best = float(doc["metrics"].get("best_val_loss", float("inf")))
        set_rng_state(doc["rng"])
        ranks = doc.get("mid_epoch")
        if ranks:
            if len(ranks) != self.info.world_size:
                raise ValueError(
                    f"{self.out / LAST}: saved mid-epoch by {len(ranks)} ranks; resume it with as many "
                    f"(--nproc_per_node), not {self.info.world_size}"
                )
            self.rank_state = ranks[self.info.rank]
            set_rng_state(self.rank_state["rng"])

    def fit(self) -> dict[str, float]:
        """Train from ``self.epoch`` to ``cfg.epochs`` (or ``cfg.max_steps``); returns the last epoch's record."""
        if self.info.is_main:
            save_config(self.cfg, self.out / "config.yaml")
        record: dict[str, float] = {}
        while self.epoch < self.cfg.epochs and not self.stopped:
            record = self.run_epoch() or record
            self.stopped = self.stopped or 0 < self.cfg.max_steps <= self.step
        if self.logger is not None:
            self.logger.close()
            plot_loss_curve(self.logger.path, self.out / "loss.png")
        return record

    def _set_epoch(self, epoch: int) -> None:
        if self.sampler is not None:
            self.sampler.set_epoch(epoch)
        else:
            self.train_set.set_epoch(epoch)

    def run_epoch(self) -> dict[str, float] | None:
        """One epoch (or the rest of one); None when ``max_steps`` stopped it midway."""
        cfg = self.cfg
        self._set_epoch(self.epoch)
        lr = self.optimizer.param_groups[0]["lr"]
        done = self._train_epoch()
        if done is None:
            return None
        train_loss, seconds, samples = done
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
            if isinstance(self.val_set, IterableDataset):
                self.val_set.set_epoch(0)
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
        """Forward + backward of one micro-batch (loss scaled by 1/accum); DDP syncs gradients only on ``sync``.
        With ``precision`` bf16 the forward pass and the loss run under bfloat16 autocast."""
        ctx = self.net.no_sync() if (self.info.enabled and not sync) else contextlib.nullcontext()
        bf16 = self.cfg.precision == "bf16"
        with ctx:
            with torch.autocast(self.info.device.type, dtype=torch.bfloat16, enabled=bf16):
                lp, traj, *route = self.net(*batch.model_inputs())
                route_nll = route[0].float() if route else None
                out = densetnt_loss(lp.float(), traj.float(), batch, self.cfg.loss, route_nll)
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

    def _wants_state(self, micro_index: int) -> bool:
        """Whether the optimizer step that micro-batch ``micro_index`` may complete writes a mid-epoch checkpoint."""
        if (micro_index + 1) % self.accum:
            return False
        nxt, every = self.step + 1, self.cfg.checkpoint_every_steps
        return (every > 0 and nxt % every == 0) or nxt == self.cfg.max_steps

    def _batches(self, first: int):
        """(micro index, batch, is last of the epoch, loader state after it or None) of this epoch; every rank
        agrees on the last one (a stream's shards differ in length: the epoch ends when the first runs out)."""
        it = iter(self.loader)
        nxt = next(it, None)
        i = first
        if not all_true(nxt is not None, self.info):
            return
        while True:
            cur = nxt
            state = self.loader.state_dict() if self._wants_state(i) else None
            nxt = next(it, None)
            last = not all_true(nxt is not None, self.info)
            yield i, cur, last, state
            if last:
                return
            i += 1

    def _train_epoch(self) -> tuple[float, float, int] | None:
        """One pass over this rank's shard; (mean loss over all ranks, seconds, samples of all ranks), or None when
        ``max_steps`` stopped it midway (after writing a mid-epoch checkpoint)."""
        self.model.train()
        self.optimizer.zero_grad(set_to_none=True)
        info, cfg = self.info, self.cfg
        tally = {"loss_sum": 0.0, "samples": 0, "seconds": 0.0, "micro": 0}
        if self.rank_state is not None:
            self.loader.load_state_dict(self.rank_state["loader"])
            tally.update({k: self.rank_state[k] for k in tally})
            self.rank_state = None
        total = None if self.streaming else len(self.sampler) * info.world_size
        label, done = f"epoch {self.epoch + 1}/{cfg.epochs}", tally["samples"] * info.world_size  # done: a resume's
        bar = Progress([], label, total=total, unit="samples", silent=not info.is_main, done=done)
        start = window_start = time.perf_counter()
        window: list[LossOutput] = []
        window_n, wait_s = 0, 0.0
        fetched = time.perf_counter()
        for i, batch, last, state in self._batches(tally["micro"]):
            wait_s += time.perf_counter() - fetched
            sync = (i + 1) % self.accum == 0 or last
            out = self.micro_step(batch.to(info.device), sync)
            tally["loss_sum"] += float(out.total.detach()) * batch.size
            tally["samples"] += batch.size
            tally["micro"] = i + 1
            window_n += batch.size * info.world_size  # every rank's batch is as large (but an epoch's last)
            window.append(out)
            bar.note = f"loss {float(out.total.detach()):.3f} lr {self.optimizer.param_groups[0]['lr']:.2e}"
            bar.advance(batch.size * info.world_size)
            if sync:
                self.optimizer_step()
                if self.step % cfg.log_every_steps == 0:
                    now = time.perf_counter()
                    self._log_window(window, window_n / max(now - window_start, 1e-9), wait_s / (now - window_start))
                    window, window_n, window_start, wait_s = [], 0, now, 0.0
                if state is not None and not last:
                    tally["seconds"] += time.perf_counter() - start
                    start = time.perf_counter()
                    self._save_mid_epoch(state, tally)
                    if self.step == cfg.max_steps:
                        bar.close()
                        return None
            fetched = time.perf_counter()
        bar.close()
        seconds = tally["seconds"] + time.perf_counter() - start
        sums = torch.tensor([tally["loss_sum"], float(tally["samples"])], dtype=torch.float64, device=info.device)
        total_t = all_reduce_sum(sums, info)
        return float(total_t[0] / total_t[1].clamp(min=1)), seconds, int(total_t[1])

    def _save_mid_epoch(self, loader_state: dict, tally: dict) -> None:
        """``checkpoint.pt`` inside an epoch: the weights and optimiser now, and every rank's loader position,
        RNG state and epoch tallies (gathered to the main rank, which writes)."""
        ranks = gather_objects({"loader": loader_state, "rng": rng_state(), **tally}, self.info)
        if self.info.is_main:
            metrics = {"best_val_loss": self.best}
            args = (self.cfg, self.model, self.optimizer, self.scheduler, self.epoch, self.step, metrics)
            save_checkpoint(self.out / LAST, *args, mid_epoch=ranks)
            self.logger.log("checkpoint", self.step, epoch=self.epoch, micro_batches=tally["micro"])

    def _log_window(self, window: list[LossOutput], samples_per_s: float, loader_share: float) -> None:
        if self.logger is None or not window:
            return
        goal = torch.stack([o.goal for o in window]).mean(0).tolist()
        record = {
            "epoch": self.epoch,
            "loss": sum(float(o.total.detach()) for o in window) / len(window),
            "completion_loss": sum(float(o.completion) for o in window) / len(window),
            "lr": self.optimizer.param_groups[0]["lr"],
            "samples_per_s": samples_per_s,
            "loader_wait_share": loader_share,
        }
        record.update({f"goal_loss@{h:g}s": g for h, g in zip(self.cfg.model.horizons_s, goal)})
        self.logger.log("train", self.step, **record)
