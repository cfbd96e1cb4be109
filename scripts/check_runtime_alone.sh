#!/usr/bin/env bash
# Installs densetnt-rt alone into a fresh virtual environment, checks that torch, onnx and the training package
# are absent, and runs the command-line tool on the committed example scenes.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null || PY=python3
venv=$(mktemp -d)/rt-venv
trap 'rm -rf "$(dirname "$venv")"' EXIT
"$PY" -m venv "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check ./runtime 2>&1 | grep -v "is ignored" || true
"$venv/bin/python" - <<'PY'
import importlib.util, sys
for name in ("torch", "onnx", "densetnt", "densetnt_export"):
    assert importlib.util.find_spec(name) is None, f"{name} is importable in the runtime-only venv"
import densetnt_rt, densetnt_rt.cli, densetnt_rt.vectorise, densetnt_rt.goals, densetnt_rt.pipeline  # noqa: E401
print("runtime-only venv: densetnt_rt imports; torch, onnx and densetnt are absent")
PY
cd "$(mktemp -d)"  # run from elsewhere so the checkout's sources cannot be picked up
"$venv/bin/densetnt-rt" --version
examples=$("$venv/bin/python" -c "import densetnt_rt, pathlib; print(pathlib.Path(densetnt_rt.__file__).parent / 'examples')")
"$venv/bin/densetnt-rt" summary "$examples"
