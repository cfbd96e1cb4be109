"""Fixtures of the reader tests."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def waymo_dir(shared_data: Path) -> Path:
    d = shared_data / "waymo"
    if not d.is_dir():
        pytest.skip(f"Waymo scenes not found at {d}")
    return d
