"""Means of per-sample metrics per agent type and overall, plus mAP, NaN-safe.

Per-sample values (``{"minADE@3s": 0.7, "MR@3s": 0.0, ...}``) are averaged per agent type over the
samples where they are finite: a NaN (e.g. a horizon whose ground truth is invalid) is not counted, and a
key with no finite value at all is NaN. mAP and soft mAP are not means of samples: they are computed
from a :class:`~densetnt_rt.metrics.waymo_map.MapAccumulator` per (agent type, horizon label).

Every key ``"<metric>@<label>"`` also yields ``"<metric>"``, the mean over its labels (horizons) with a
finite value, as the Waymo leaderboard and the paper's Table 3 report per-type numbers.

The ``"all"`` row is, by default (``overall="types"``), the mean over agent types of the per-type values,
which is how the leaderboard's and the paper's overall numbers are formed (0.3281 mAP = mean of 0.3698,
0.3342, 0.2802). ``overall="samples"`` pools every sample instead (and pools the mAP buckets of all
types, as Waymo's ``AccumulateAcrossTypes`` does).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping
from typing import Final

import numpy as np

from densetnt_rt.metrics.trajectory_type import TrajectoryType
from densetnt_rt.metrics.waymo import WaymoSampleResult
from densetnt_rt.metrics.waymo_map import MapAccumulator

OVERALL: Final = "all"
OVERALL_MODES: Final = ("types", "samples")


def finite_mean(values: Iterable[float]) -> float:
    """Mean of the finite values; NaN when there are none."""
    kept = [v for v in values if math.isfinite(v)]
    return float(np.mean(kept)) if kept else float("nan")


def add_horizon_means(row: Mapping[str, float]) -> dict[str, float]:
    """``row`` plus ``"<metric>"`` = finite mean of every ``"<metric>@<label>"``."""
    groups: dict[str, list[float]] = defaultdict(list)
    for key, value in row.items():
        if "@" in key:
            groups[key.split("@", 1)[0]].append(value)
    return {**row, **{name: finite_mean(vals) for name, vals in groups.items()}}


class MetricAccumulator:
    """Collects per-sample metrics with an agent type; :meth:`compute` returns the table."""

    def __init__(self, merge_right_u_turn: bool = True) -> None:
        self.merge_right_u_turn = merge_right_u_turn
        self._sums: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
        self._counts: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
        self._maps: dict[str, dict[str, MapAccumulator]] = defaultdict(dict)

    def add(self, agent_type: str, values: Mapping[str, float]) -> None:
        """Add one sample's values (NaN values are recorded as "not measured")."""
        _check_type(agent_type)
        sums, counts = self._sums[agent_type], self._counts[agent_type]
        for key, value in values.items():
            counts[key] += 0  # the key exists even if never finite
            if math.isfinite(value):
                sums[key] += float(value)
                counts[key] += 1

    def add_map(
        self,
        agent_type: str,
        label: str,
        probs: np.ndarray,
        matches: np.ndarray | None,
        trajectory_type: TrajectoryType | None,
    ) -> None:
        """Add one sample to the mAP of (agent type, horizon label); see :meth:`MapAccumulator.add`."""
        _check_type(agent_type)
        maps = self._maps[agent_type]
        if label not in maps:
            maps[label] = MapAccumulator(self.merge_right_u_turn)
        maps[label].add(probs, matches, trajectory_type)

    def add_waymo(
        self, agent_type: str, result: WaymoSampleResult, probs: np.ndarray, trajectory_type: TrajectoryType | None
    ) -> None:
        """Add the values and the mAP samples of :func:`~densetnt_rt.metrics.waymo.evaluate_waymo_sample`."""
        self.add(agent_type, result.values)
        for label, matches in result.matches.items():
            self.add_map(agent_type, label, probs, matches, trajectory_type)

    def counts(self) -> dict[str, dict[str, int]]:
        """Number of finite values per agent type and key."""
        return {t: dict(c) for t, c in self._counts.items()}

    def compute(self, overall: str = "types") -> dict[str, dict[str, float]]:
        """``{agent_type: {key: value}, "all": {key: value}}``; see the module docstring."""
        if overall not in OVERALL_MODES:
            raise ValueError(f"overall must be one of {OVERALL_MODES}, got {overall!r}")
        types = sorted(set(self._counts) | set(self._maps))
        rows = {t: self._row(t) for t in types}
        rows[OVERALL] = self._pooled_row() if overall == "samples" else _mean_of_rows(rows.values())
        return {name: add_horizon_means(row) for name, row in rows.items()}

    def _row(self, agent_type: str) -> dict[str, float]:
        sums, counts = self._sums.get(agent_type, {}), self._counts.get(agent_type, {})
        row = {k: (sums.get(k, 0.0) / n if n else float("nan")) for k, n in counts.items()}
        for label, acc in self._maps.get(agent_type, {}).items():
            row.update(_map_values(label, acc))
        return row

    def _pooled_row(self) -> dict[str, float]:
        sums: dict[str, float] = defaultdict(float)
        counts: dict[str, int] = defaultdict(int)
        for t in self._counts:
            for k, n in self._counts[t].items():
                sums[k] += self._sums[t].get(k, 0.0)
                counts[k] += n
        row = {k: (sums[k] / n if n else float("nan")) for k, n in counts.items()}
        pooled: dict[str, MapAccumulator] = {}
        for maps in self._maps.values():
            for label, acc in maps.items():
                pooled.setdefault(label, MapAccumulator(self.merge_right_u_turn)).merge(acc)
        for label, acc in pooled.items():
            row.update(_map_values(label, acc))
        return row


class RecordingAccumulator(MetricAccumulator):
    """Records every sample added instead of summing it; :meth:`replay` adds them to another accumulator.

    Float sums depend on their order, so work split over processes merges exactly by replaying each part's
    records into one accumulator in the order a single process would have added them.
    """

    def __init__(self) -> None:
        super().__init__()
        self.records: list[tuple] = []

    def add(self, agent_type: str, values: Mapping[str, float]) -> None:
        _check_type(agent_type)
        self.records.append(("add", agent_type, dict(values)))

    def add_map(
        self,
        agent_type: str,
        label: str,
        probs: np.ndarray,
        matches: np.ndarray | None,
        trajectory_type: TrajectoryType | None,
    ) -> None:
        _check_type(agent_type)
        self.records.append(("add_map", agent_type, label, probs, matches, trajectory_type))

    def replay(self, into: MetricAccumulator) -> None:
        self.replay_records(self.records, into)

    @staticmethod
    def replay_records(records: list[tuple], into: MetricAccumulator) -> None:
        """Add ``records`` (a RecordingAccumulator's, e.g. sent back by another process) to ``into``, in order."""
        for name, *args in records:
            getattr(into, name)(*args)


def _map_values(label: str, acc: MapAccumulator) -> dict[str, float]:
    return {
        f"mAP@{label}": acc.mean_average_precision(soft=False),
        f"soft_mAP@{label}": acc.mean_average_precision(soft=True),
    }


def _mean_of_rows(rows: Iterable[Mapping[str, float]]) -> dict[str, float]:
    rows = list(rows)
    keys = list(dict.fromkeys(k for row in rows for k in row))
    return {k: finite_mean(row[k] for row in rows if k in row) for k in keys}


def _check_type(agent_type: str) -> None:
    if agent_type == OVERALL:
        raise ValueError(f"agent type {OVERALL!r} is reserved for the overall row")
