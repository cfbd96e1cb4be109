"""The example in docs/python-api.md runs as written with the shipped pack and prints what it says; the names it
documents are exported by ``densetnt_rt``."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import densetnt_rt

DOC = Path(__file__).resolve().parents[2] / "docs" / "python-api.md"


def test_the_documented_example_runs():
    code = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)
    assert len(code) == 1
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code[0], str(DOC), "exec"), {})
    lines = out.getvalue().splitlines()
    assert lines[0] == "car-7 vehicle (6, 80, 2)"
    x, y = map(float, re.search(r"most likely 8 s position \[(\S+)\s+(\S+)\]", lines[1]).groups())
    assert 20.0 < x < 110.0 and abs(y) < 6.0, lines[1]  # eastwards along its lane, 8 m/s for 8 s give or take


def test_the_documented_names_are_exported():
    documented = re.search(r"directly\n\((.*?)\), and", DOC.read_text(), re.S).group(1)
    names = re.findall(r"`(\w+)`", documented)
    assert set(names) == set(densetnt_rt.__all__) - {"__version__"}
    for name in names:
        assert getattr(densetnt_rt, name).__name__ == name
