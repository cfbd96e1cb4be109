"""Tests here use torch: one thread each (see tests/torch_threads.py)."""

from tests.torch_threads import _one_torch_thread  # noqa: F401 - an autouse fixture
