"""densetnt-rt: the DenseTNT motion-prediction runtime (numpy + onnxruntime, no torch).

The public API (docs/python-api.md)::

    from densetnt_rt import Predictor, Scene, Track, MapData, Lane, load_scene

    predictor = Predictor.load()              # the pack shipped inside the package (or a bundle / pack path)
    for p in predictor.predict(load_scene("scene.json.gz")):
        p.trajectories                        # (K, T, 2) world-frame positions at the scene's rate
        p.probabilities                       # (K,)

Names resolve on first use, so ``import densetnt_rt`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "Predictor": "densetnt_rt.predictor",
    "StreamingPredictor": "densetnt_rt.predictor",
    "TargetPrediction": "densetnt_rt.predictor",
    "Scene": "densetnt_rt.scene",
    "Track": "densetnt_rt.scene",
    "MapData": "densetnt_rt.scene",
    "Lane": "densetnt_rt.scene",
    "Polyline": "densetnt_rt.scene",
    "Polygon": "densetnt_rt.scene",
    "StopSign": "densetnt_rt.scene",
    "SignalState": "densetnt_rt.scene",
    "load_scene": "densetnt_rt.scene",
    "save_scene": "densetnt_rt.scene",
    "scene_from_dict": "densetnt_rt.scene",
    "scene_to_dict": "densetnt_rt.scene",
    "InputError": "densetnt_rt.errors",
    "ModelError": "densetnt_rt.errors",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'densetnt_rt' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
