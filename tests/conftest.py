"""Shared fixtures: the real recorded scenes in ../shared/data (skipped when absent) and tiny hand scenes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from densetnt.realdata import real_data_location

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = real_data_location()  # $DENSETNT_REAL_DATA, else ../shared/data beside the checkout
# subprocess timeouts are hang guards, not speed checks: generous, and scaled on slow machines
TIMEOUT_SCALE = float(os.environ.get("DENSETNT_TEST_TIMEOUT_SCALE") or 1.0)


def timeout_s(base_s: float) -> float:
    """``base_s`` times $DENSETNT_TEST_TIMEOUT_SCALE (default 1)."""
    return base_s * TIMEOUT_SCALE


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The folder of real recorded scenes; tests that need it skip with a reason when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real recorded scenes not found at {SHARED_DATA} (see the README's Data section)")
    return SHARED_DATA
