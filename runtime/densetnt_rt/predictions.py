"""The ``densetnt.predictions/1`` JSON-lines output: one line per scenario."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Final

import numpy as np

from densetnt_rt.predictor import TargetPrediction

PREDICTIONS_FORMAT: Final = "densetnt.predictions/1"


def prediction_record(scenario_id: str, preds: list[TargetPrediction], model_info: Mapping[str, Any]) -> dict:
    """The JSON object of one scenario's predictions (trajectories at the scene's rate, one step after now)."""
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
                    {"probability": round(float(prob), 6), "3s": g[0].round(3).tolist(), "5s": g[1].round(3).tolist(),
                     "8s": g[2].round(3).tolist()}
                    for prob, g in zip(p.probabilities, p.goals)
                ],
            }
            for p in preds
        ],
    }
