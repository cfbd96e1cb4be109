#!/usr/bin/env bash
# Installs densetnt-rt alone (with its plot, waymo and av2 extras) into a fresh virtual environment, checks that
# torch, onnx and the training package are absent there, and runs densetnt-rt predict on the committed example
# scenes, on the real fixtures converted by the training package beforehand, and straight on every real dataset
# file in ../shared/data (Waymo TFRecords, Argoverse 2 folders), with the shipped pack and a tiny exported bundle.
# Usage: scripts/check_runtime_alone.sh  (from .ci/run, after the main .venv exists)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null || PY=python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# prepared with the full environment: a tiny exported bundle and the converted real scenes
.venv/bin/python scripts/tiny_bundle.py "$work/bundle"
shared=$(.venv/bin/python -c "from densetnt.realdata import real_data_location; print(real_data_location())")
if [ -d "$shared" ]; then
  .venv/bin/densetnt convert --from waymo "$shared/waymo" -o "$work/real"
  .venv/bin/densetnt convert --from av2 "$shared/av2" "$shared/av2_sensor" -o "$work/real" --workers 2
else
  echo "note: $shared is absent: the real-scene prediction check is skipped"
fi

"$PY" -m venv "$work/rt-venv"
"$work/rt-venv/bin/python" -m pip install -q --disable-pip-version-check "./runtime[plot,waymo,av2]" 2>&1 | grep -v "is ignored" || true
cd "$work"  # run from elsewhere so the checkout's sources cannot be picked up
"$work/rt-venv/bin/python" - <<'PY'
import importlib.util
for name in ("torch", "onnx", "densetnt", "densetnt_export"):
    assert importlib.util.find_spec(name) is None, f"{name} is importable in the runtime-only venv"
import pathlib
import densetnt_rt.cli, densetnt_rt.predictor, densetnt_rt.pipeline  # noqa: E401
shipped = sorted(str(p) for p in pathlib.Path(densetnt_rt.__file__).parent.rglob("weights.npz"))
assert not shipped, f"the runtime wheel ships torch weights it never reads: {shipped}"
print("runtime-only venv: densetnt_rt imports; torch, onnx and densetnt are absent; no torch weights shipped")
PY
rt="$work/rt-venv/bin/densetnt-rt"
examples=$("$work/rt-venv/bin/python" -c "import densetnt_rt, pathlib; print(pathlib.Path(densetnt_rt.__file__).parent / 'examples')")
"$rt" --version
"$rt" summary "$examples"
"$rt" predict "$examples" --model "$work/bundle" -o "$work/examples.jsonl" --plot "$work/pictures"
test "$(wc -l < "$work/examples.jsonl")" -eq "$(ls "$examples" | wc -l)"
if [ -d "$work/real" ]; then
  "$rt" predict "$work/real" --model "$work/bundle" -o "$work/real.jsonl"
  test "$(wc -l < "$work/real.jsonl")" -eq 15
  # the dataset files themselves, no conversion and no training package: one line per scenario
  "$rt" predict "$shared/waymo" "$shared/waymo_gd" "$shared/av2" "$shared/av2_sensor" -o "$work/datasets.jsonl"
  want=$(( $(ls "$shared/waymo" | grep -c tfrecord) + $(ls "$shared/waymo_gd" | grep -c tfrecord) + $(ls "$shared/av2" | wc -l) + $(ls "$shared/av2_sensor" | wc -l) ))
  test "$(wc -l < "$work/datasets.jsonl")" -eq "$want"
fi
# the shipped pack: listing it checks every manifest (sha256 of each graph); a missing or corrupt pack fails here
"$rt" models
"$rt" predict "$examples" -o "$work/default_pack.jsonl"  # the README demo: the default pack, no --model
test "$(wc -l < "$work/default_pack.jsonl")" -eq "$(ls "$examples" | wc -l)"
echo "runtime-only checks passed"
