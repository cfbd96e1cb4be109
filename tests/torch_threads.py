"""One torch thread per test: these tensors are tiny, and on a shared 2-core machine OpenMP threads waiting
for a preempted sibling make steps 10x slower. Imported by the conftest of each folder whose tests use torch."""

from __future__ import annotations

import pytest
import torch


@pytest.fixture(autouse=True)
def _one_torch_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
