"""What the accuracy and learning benchmarks share: the real recorded scenes (named sets of
:mod:`densetnt.realdata`), the synthetic test split and the Markdown table format."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path

from densetnt.realdata import REAL_SETS, read_real_set
from densetnt.synth.config import TEST_SEED
from densetnt_rt.scene import Scene

ROOT = Path(__file__).resolve().parents[1]
WAYMO_STEPS = 80
WAYMO_KEYS = (
    "minADE@3s",
    "minFDE@3s",
    "MR@3s",
    "minADE@5s",
    "minFDE@5s",
    "MR@5s",
    "minADE@8s",
    "minFDE@8s",
    "MR@8s",
    "mAP",
)


def real_sets(names: Iterable[str] = REAL_SETS, max_scenes: int | None = None) -> dict[str, list[Scene]]:
    """Scenes of each named real set (the first ``max_scenes`` of each when given); sets without data (no
    ../shared/data, or none of the set's files) are left out."""
    out = {}
    for name in names:
        scenes = read_real_set(name)[:max_scenes]
        if scenes:
            out[name] = scenes
    return out


def synth_test_scenes(agent: str, n: int) -> Iterator[Scene]:
    """The seeded synthetic test split, generated lazily: scenes TEST_SEED .. + n - 1 centred on
    ``agent`` targets."""
    from densetnt.synth import generate_scene

    return (generate_scene(TEST_SEED + i, target_type=agent) for i in range(n))


def fmt(v) -> str:
    return f"{v:.3f}" if isinstance(v, float) else str(v)


def table(rows: dict[str, dict], keys, first: str = "predictor", missing: str = "nan") -> list[str]:
    """A Markdown table: one row per name, one column per key (missing keys print ``missing``)."""
    out = [f"| {first} | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
    for name, r in rows.items():
        out.append(f"| {name} | " + " | ".join(fmt(r[k]) if k in r else missing for k in keys) + " |")
    return out


def cpu_name() -> str:
    """The CPU's model name from /proc/cpuinfo ("unknown" elsewhere)."""
    try:
        return next(
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        )
    except (OSError, StopIteration):
        return "unknown"
