"""``densetnt train``: train one DenseTNT model per agent type, in one process or under torchrun (DDP)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import click

from densetnt_rt.errors import DenseTNTError
from densetnt_rt.scene.model import PREDICTED_TYPES as AGENT_TYPES


def default_config_path(agent_type: str) -> Path:
    """The packaged recipe ``densetnt/configs/<agent_type>.yaml``."""
    return Path(str(resources.files("densetnt") / "configs" / f"{agent_type}.yaml"))


def option_overrides(**given) -> list[str]:
    """Dotted overrides for the options the user gave (None means not given)."""
    keys = {
        "agent_type": "data.agent_type",
        "train_dir": "data.train_dir",
        "val_dir": "data.val_dir",
        "cache_dir": "data.cache_dir",
        "workers": "data.num_workers",
        "out_dir": "out_dir",
        "epochs": "epochs",
        "batch_size": "batch_size",
        "device": "device",
        "seed": "seed",
        "lr": "optim.lr",
        "max_steps": "max_steps",
        "checkpoint_every": "checkpoint_every_steps",
        "precision": "precision",
    }
    out = [f"{keys[k]}={v}" for k, v in given.items() if k in keys and v is not None]
    if given.get("synth"):
        out.append("data.source=synth")
    if given.get("tensorboard"):
        out.append("tensorboard=true")
    return out


def resolve_config(config_path: str | None, resume: bool, out_dir: str | None, overrides: list[str]):
    """The TrainConfig to run: the checkpoint's on --resume, else the YAML recipe; overrides on top."""
    from densetnt.train.checkpoint import LAST, load_checkpoint
    from densetnt.train.config import TrainConfig, apply_overrides, load_config

    if resume:
        if out_dir is None:
            raise click.UsageError("--resume needs --out (the run folder holding checkpoint.pt)")
        doc = load_checkpoint(Path(out_dir) / LAST)
        return TrainConfig.from_dict(apply_overrides(doc["config"], overrides))
    agent = next((o.split("=", 1)[1] for o in overrides if o.startswith("data.agent_type=")), "vehicle")
    return load_config(config_path or default_config_path(agent), overrides)


def describe_data(trainer) -> str:
    if trainer.streaming:
        return f"{len(trainer.train_set.inputs)} inputs streamed"
    return f"{len(trainer.train_set)} samples"


@click.command("train")
@click.option("--agent-type", type=click.Choice(AGENT_TYPES), help="Targets to train on (picks the default recipe).")
@click.option("--config", "config_path", type=click.Path(exists=True, dir_okay=False), help="YAML recipe.")
@click.option(
    "--train-dir",
    type=click.Path(exists=True),
    help="Folder of Waymo TFRecords, Argoverse 2 scenario folders (both streamed) or densetnt.scene/1 files.",
)
@click.option("--val-dir", type=click.Path(exists=True), help="Folder of validation inputs (the same kinds).")
@click.option("--synth", is_flag=True, default=None, help="Train on on-the-fly synthetic scenes.")
@click.option("--cache-dir", type=click.Path(file_okay=False), help="Preprocessed-sample cache [OUT/cache].")
@click.option("-o", "--out", "out_dir", type=click.Path(file_okay=False), help="Run folder (checkpoints, logs).")
@click.option("--epochs", type=click.IntRange(1), help="Number of epochs [16].")
@click.option("--batch-size", type=click.IntRange(1), help="Targets per step and rank [64].")
@click.option("--lr", type=float, help="Initial learning rate [1e-3].")
@click.option("--device", help="cpu, cuda or cuda:N [cpu]; under torchrun each rank takes cuda:LOCAL_RANK.")
@click.option("--workers", type=click.IntRange(0), help="DataLoader worker processes [0].")
@click.option("--seed", type=int, help="Seed of the initial weights and the data order [0].")
@click.option("--precision", type=click.Choice(["fp32", "bf16"]), help="bf16: autocast forward and loss [fp32].")
@click.option("--checkpoint-every", type=click.IntRange(0), help="Also checkpoint every N optimizer steps [0: off].")
@click.option("--max-steps", type=click.IntRange(0), help="Stop after N optimizer steps in all [0: no limit].")
@click.option("--tensorboard", is_flag=True, default=None, help="Also log to TensorBoard (if installed).")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Dotted override, e.g. optim.lr=3e-4.")
@click.option("--resume", is_flag=True, help="Continue the run in --out exactly where its checkpoint stopped.")
def command(config_path, resume, sets, **given) -> None:
    """Train DenseTNT (or the sparse TNT baseline: --set data.goals.mode=sparse).

    Multi-process: torchrun --nproc_per_node=2 -m densetnt train ...
    """
    import torch

    from densetnt.train.distributed import cleanup, init_distributed
    from densetnt.train.trainer import Trainer

    try:
        cfg = resolve_config(config_path, resume, given.get("out_dir"), option_overrides(**given) + list(sets))
        info = init_distributed(cfg.device, cfg.dist_timeout_s)
    except (DenseTNTError, ValueError, RuntimeError) as e:
        raise click.ClickException(str(e)) from None
    try:
        trainer = Trainer(cfg, info, resume=resume)
        if info.is_main:
            n = sum(p.numel() for p in trainer.model.parameters())
            click.echo(
                f"training the {cfg.data.agent_type} model ({n / 1e6:.2f} M parameters, {cfg.data.goals.mode}"
                f" goals) on {describe_data(trainer)}, {info.world_size} x {info.device}, "
                f"{torch.get_num_threads()} threads, from epoch {trainer.epoch} -> {cfg.out_dir}",
                err=True,
            )
        record = trainer.fit()
    except (DenseTNTError, ValueError, FileNotFoundError) as e:
        raise click.ClickException(str(e)) from None
    finally:
        cleanup(info)
    if info.is_main and record:
        keys = ("epoch", "train_loss", "val_loss", "val_minADE", "val_minFDE", "val_MR", "samples_per_s")
        click.echo(" ".join(f"{k}={record[k]:.4g}" for k in keys if k in record and record[k] is not None))
