"""The ``densetnt.predictions/1`` JSON-lines output: one line per scenario."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Final

import numpy as np

from densetnt_rt.predictor import TargetPrediction

PREDICTIONS_FORMAT: Final = "densetnt.predictions/1"


def goal_labels(horizons_s) -> tuple[str, ...]:
    """(3.0, 5.0, 8.0) -> ("3s", "5s", "8s")."""
    return tuple(f"{float(h):g}s" for h in horizons_s)


def prediction_record(scenario_id: str, preds: list[TargetPrediction], model_info: Mapping[str, Any]) -> dict:
    """The JSON object of one scenario's predictions (trajectories at the model's rate, ``dt_s`` in each model's
    provenance, from one step after now; the scene's rate too unless it was resampled from another one).
    model_info: per bundle agent type, its provenance (``horizons_s`` there names the goals; default 3/5/8 s)."""
    labels = {t: goal_labels(info.get("horizons_s") or (3.0, 5.0, 8.0)) for t, info in model_info.items()}
    return {
        "format": PREDICTIONS_FORMAT,
        "scenario_id": scenario_id,
        "model": dict(model_info),
        "predictions": [
            {
                "track_id": p.track_id,
                "agent_type": p.agent_type,
                "model": p.model,
                "fallback_goals": p.fallback,
                "modes": [
                    {"probability": round(float(prob), 6), "trajectory": np.round(traj, 3).tolist()}
                    for prob, traj in zip(p.probabilities, p.trajectories)
                ],
                "goals": [
                    {
                        "probability": round(float(prob), 6),
                        **{
                            label: xy.round(3).tolist()
                            for label, xy in zip(labels.get(p.model, goal_labels((3, 5, 8))), g)
                        },
                    }
                    for prob, g in zip(p.probabilities, p.goals)
                ],
            }
            for p in preds
        ],
    }
