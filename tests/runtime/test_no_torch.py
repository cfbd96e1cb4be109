"""The runtime never imports torch, onnx or the training package (checked in a clean subprocess)."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import densetnt_rt


def test_importing_every_runtime_module_pulls_in_no_torch():
    modules = [m.name for m in pkgutil.walk_packages(densetnt_rt.__path__, "densetnt_rt.")]
    assert "densetnt_rt.vectorise.vectoriser" in modules and "densetnt_rt.cli" in modules
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'onnx', 'densetnt', 'densetnt_export'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"runtime imported: {out.stdout.strip()}"
