"""Export a tiny random-weight model (hidden 16) as a bundle, for CI's runtime-only checks.

python scripts/tiny_bundle.py OUT_DIR
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from densetnt.model import DenseTNT, ModelConfig
from densetnt_export.bundle import export_bundle
from densetnt_export.config import BundleConfig

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.scenes import straight_road_scene  # noqa: E402

if __name__ == "__main__":
    torch.manual_seed(0)
    model = DenseTNT(ModelConfig(hidden_size=16)).eval()
    result = export_bundle(
        model, BundleConfig(), Path(sys.argv[1]), scenes=[("straight", straight_road_scene())], overwrite=True
    )
    print(f"tiny bundle written to {result.path}")
