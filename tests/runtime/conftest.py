"""Fixtures of the runtime tests: the shipped pack and its first example scene, loaded once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

import densetnt_rt
from densetnt_rt.predictor import Predictor
from densetnt_rt.scene.io import load_scene

EXAMPLES = Path(densetnt_rt.__file__).parent / "examples"


@pytest.fixture(scope="session")
def example():
    """The first example scene shipped inside the runtime."""
    return load_scene(sorted(EXAMPLES.glob("*.json.gz"))[0])


@pytest.fixture(scope="session")
def predictor():
    """The shipped pack on one thread."""
    return Predictor.load(threads=1)
