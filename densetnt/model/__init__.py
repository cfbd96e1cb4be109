"""The DenseTNT network in torch: layers, sub-graph, global graph, goal scorer, completer, torch backend.

The package imports lazily (PEP 562): ``densetnt.model.config`` (the configuration, read by the training configs
and by ``densetnt eval`` on ONNX packs) never imports torch; ``DenseTNT`` and ``TorchBackend`` do."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from densetnt.model.config import ModelConfig

if TYPE_CHECKING:
    from densetnt.model.densetnt import DenseTNT
    from densetnt.model.torch_backend import TorchBackend

__all__ = ["DenseTNT", "ModelConfig", "TorchBackend"]


def __getattr__(name: str) -> Any:
    if name == "DenseTNT":
        from densetnt.model.densetnt import DenseTNT

        return DenseTNT
    if name == "TorchBackend":
        from densetnt.model.torch_backend import TorchBackend

        return TorchBackend
    raise AttributeError(f"module 'densetnt.model' has no attribute {name!r}")
