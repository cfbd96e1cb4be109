"""The vectoriser: scenes -> target-centric polylines in the encoder graph's layout."""

from densetnt_rt.vectorise.batch import VectorBatch
from densetnt_rt.vectorise.config import VectoriserConfig
from densetnt_rt.vectorise.frame import TargetFrame
from densetnt_rt.vectorise.prepared import PreparedScene, prepare_scene
from densetnt_rt.vectorise.vectoriser import in_submap, target_frame, vectorise_scene, vectorise_targets

__all__ = [
    "PreparedScene",
    "TargetFrame",
    "VectorBatch",
    "VectoriserConfig",
    "in_submap",
    "prepare_scene",
    "target_frame",
    "vectorise_scene",
    "vectorise_targets",
]
