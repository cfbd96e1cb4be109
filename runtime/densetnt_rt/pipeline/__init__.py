"""Decoding: NMS, three-stage goal-set ranking and completion around the graphs (numpy)."""

from densetnt_rt.pipeline.config import DecodeConfig
from densetnt_rt.pipeline.encode import Encoded, encode_rows, encode_scene
from densetnt_rt.pipeline.nms import nms_goals
from densetnt_rt.pipeline.pipeline import Decoded, decode
from densetnt_rt.pipeline.ranking import joint_log_scores, mode_probabilities, top_k_sets

__all__ = [
    "DecodeConfig",
    "Decoded",
    "Encoded",
    "decode",
    "encode_rows",
    "encode_scene",
    "joint_log_scores",
    "mode_probabilities",
    "nms_goals",
    "top_k_sets",
]
