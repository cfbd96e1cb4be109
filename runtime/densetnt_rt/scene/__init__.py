"""The scene model (``densetnt.scene/1``): what readers produce and what the runtime predicts on."""

from densetnt_rt.scene.io import load_scene, save_scene, scene_from_dict, scene_to_dict
from densetnt_rt.scene.model import (
    AGENT_TYPES,
    LANE_TYPES,
    PREDICTED_TYPES,
    SCENE_FORMAT,
    SIGNAL_STATES,
    STATE_FIELDS,
    Lane,
    MapData,
    Polygon,
    Polyline,
    Scene,
    SignalState,
    StopSign,
    Track,
)

__all__ = [
    "AGENT_TYPES",
    "PREDICTED_TYPES",
    "LANE_TYPES",
    "SCENE_FORMAT",
    "SIGNAL_STATES",
    "STATE_FIELDS",
    "Lane",
    "MapData",
    "Polygon",
    "Polyline",
    "Scene",
    "SignalState",
    "StopSign",
    "Track",
    "load_scene",
    "save_scene",
    "scene_from_dict",
    "scene_to_dict",
]
