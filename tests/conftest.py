"""Shared fixtures: the real recorded scenes in ../shared/data (skipped when absent) and tiny hand scenes."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO_ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The folder of real recorded scenes; tests that need it skip with a reason when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real recorded scenes not found at {SHARED_DATA} (see the README's Data section)")
    return SHARED_DATA
