"""The DenseTNT network in torch: layers, sub-graph, global graph, goal scorer, completer, torch backend."""

from densetnt.model.config import ModelConfig
from densetnt.model.densetnt import DenseTNT
from densetnt.model.torch_backend import TorchBackend

__all__ = ["DenseTNT", "ModelConfig", "TorchBackend"]
