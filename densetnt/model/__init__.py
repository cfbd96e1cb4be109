"""The DenseTNT network in torch: layers, sub-graph, global graph, goal scorer, completer, torch backend."""

from densetnt.model.config import ModelConfig
from densetnt.model.densetnt import CompleteGraph, DenseTNT, EncodeGraph, ScoreGoalsGraph
from densetnt.model.torch_backend import TorchBackend

__all__ = ["CompleteGraph", "DenseTNT", "EncodeGraph", "ModelConfig", "ScoreGoalsGraph", "TorchBackend"]
