"""densetnt-rt: the DenseTNT motion-prediction runtime (numpy + onnxruntime, no torch)."""

__version__ = "0.1.0"
