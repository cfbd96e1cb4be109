"""densetnt: training, evaluation, dataset readers and export for DenseTNT."""

__version__ = "0.1.0"
