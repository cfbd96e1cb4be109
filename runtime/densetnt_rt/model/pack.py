"""Finding bundles: a bundle is a folder with ``model.json``; a pack is a folder of bundles (one per agent type)."""

from __future__ import annotations

from pathlib import Path

from densetnt_rt.errors import ModelError
from densetnt_rt.model.manifest import MANIFEST, Manifest, read_manifest

DEFAULT_PACK = Path(__file__).resolve().parents[1] / "models" / "default"


def find_manifests(path: Path) -> list[Manifest]:
    """The checked manifests of the bundle at ``path`` or of every bundle inside the pack at ``path``."""
    path = Path(path)
    if not path.exists():
        raise ModelError(f"{path}: no such model bundle or pack")
    if path.is_file() and path.name == MANIFEST:
        path = path.parent
    if (path / MANIFEST).is_file():
        return [read_manifest(path / MANIFEST)]
    bundles = sorted(p for p in path.iterdir() if (p / MANIFEST).is_file()) if path.is_dir() else []
    if not bundles:
        raise ModelError(f"{path}: not a model bundle (no {MANIFEST}) nor a pack of bundles")
    manifests = [read_manifest(b / MANIFEST) for b in bundles]
    types = [m.agent_type for m in manifests]
    dupes = sorted({t for t in types if types.count(t) > 1})
    if dupes:
        raise ModelError(f"{path}: several bundles for agent type(s) {', '.join(dupes)}")
    return manifests


def default_pack() -> Path:
    """The pack shipped inside the runtime distribution."""
    if not DEFAULT_PACK.is_dir() or not any(DEFAULT_PACK.glob(f"*/{MANIFEST}")):
        raise ModelError(
            f"no default model pack is installed (expected one in {DEFAULT_PACK}); pass --model BUNDLE_OR_PACK "
            "(export one with `densetnt export CHECKPOINT -o DIR`)"
        )
    return DEFAULT_PACK
