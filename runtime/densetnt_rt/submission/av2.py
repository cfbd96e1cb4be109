"""Argoverse 2 motion-forecasting submissions: a parquet file with one row per (scenario_id, track_id, mode) and
the columns ``scenario_id``, ``track_id`` (strings), ``probability`` (float64) and ``predicted_trajectory_x``,
``predicted_trajectory_y`` (60 float64 each: 6 s at 10 Hz), the layout of av2's ``ChallengeSubmission``.
Needs pyarrow (``pip install 'densetnt-rt[av2]'``)."""

from __future__ import annotations

from pathlib import Path

from densetnt_rt.atomic import atomic_open
from densetnt_rt.errors import InputError
from densetnt_rt.evaluation import AV2_STEPS
from densetnt_rt.submission.read import CHALLENGE_MAX_MODES as MAX_MODES
from densetnt_rt.submission.read import ScenarioPredictions

COLUMNS = ("scenario_id", "track_id", "probability", "predicted_trajectory_x", "predicted_trajectory_y")


def av2_rows(scenarios: list[ScenarioPredictions], name: str) -> dict[str, list]:
    """The submission's columns; InputError for more than 6 modes or fewer than 60 future steps."""
    cols: dict[str, list] = {c: [] for c in COLUMNS}
    for s in scenarios:
        for tid, prob, traj in zip(s.track_ids, s.probabilities, s.trajectories):
            where = f"scenario {s.scenario_id} track {tid}"
            if len(prob) > MAX_MODES:
                raise InputError(name, where, f"{len(prob)} modes; Argoverse 2 takes at most {MAX_MODES}")
            if traj.shape[1] < AV2_STEPS:
                raise InputError(name, where, f"{traj.shape[1]} future steps; Argoverse 2 needs {AV2_STEPS} at 10 Hz")
            for k in range(len(prob)):
                cols["scenario_id"].append(s.scenario_id)
                cols["track_id"].append(tid)
                cols["probability"].append(float(prob[k]))
                cols["predicted_trajectory_x"].append(traj[k, :AV2_STEPS, 0].tolist())
                cols["predicted_trajectory_y"].append(traj[k, :AV2_STEPS, 1].tolist())
    return cols


def write_av2_parquet(scenarios: list[ScenarioPredictions], out: str | Path, name: str) -> int:
    """Write the parquet atomically; returns the number of rows."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise InputError(
            str(out), "", "writing Argoverse 2 parquet needs pyarrow: pip install 'densetnt-rt[av2]'"
        ) from None
    cols = av2_rows(scenarios, name)
    table = pa.table(
        {
            "scenario_id": pa.array(cols["scenario_id"], pa.string()),
            "track_id": pa.array(cols["track_id"], pa.string()),
            "probability": pa.array(cols["probability"], pa.float64()),
            "predicted_trajectory_x": pa.array(cols["predicted_trajectory_x"], pa.list_(pa.float64())),
            "predicted_trajectory_y": pa.array(cols["predicted_trajectory_y"], pa.list_(pa.float64())),
        }
    )
    with atomic_open(out, "wb") as f:
        pq.write_table(table, f)
    return table.num_rows
