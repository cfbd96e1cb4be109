"""``model.json``: what the exporter writes next to the three graphs and the runtime checks on load."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

from densetnt_rt.errors import ModelError
from densetnt_rt.goals import GoalConfig
from densetnt_rt.pipeline import DecodeConfig
from densetnt_rt.vectorise import VectoriserConfig

BUNDLE_SCHEMA: Final = "densetnt.bundle/1"
GRAPHS: Final = ("encoder", "goal_scorer", "completer")
SHARED_GRAPHS: Final = ("context_keys", "goal_context", "context_scorer")  # a shared-context bundle has these too
STREAM_GRAPHS: Final = ("map_encoder", "agent_encoder")  # and a map_context=map one these (the map encoded apart)
MANIFEST: Final = "model.json"


@dataclass(frozen=True)
class GraphSpec:
    """One graph's entry: file, sha256, opset and its input/output signature."""

    name: str
    file: str
    sha256: str
    opset: int
    inputs: tuple[tuple[str, str], ...]  # (name, dtype)
    outputs: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Manifest:
    """A parsed, checked ``model.json`` of one bundle (one agent type)."""

    path: Path
    agent_type: str
    dt_s: float
    horizons_s: tuple[float, ...]
    future_steps: int
    vectoriser: VectoriserConfig
    goals: GoalConfig
    decode: DecodeConfig
    graphs: dict[str, GraphSpec]
    raw: dict[str, Any]

    @property
    def folder(self) -> Path:
        return self.path.parent


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_manifest(path: Path, verify_hashes: bool = True) -> Manifest:
    """Parse and check ``path`` (a model.json); graph files must exist and match their sha256."""
    where = str(path)
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as e:
        raise ModelError(f"{where}: cannot read ({e.strerror or e})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ModelError(f"{where}: not valid JSON ({e})") from None
    if not isinstance(doc, dict) or doc.get("schema") != BUNDLE_SCHEMA:
        got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise ModelError(f"{where}: schema: unknown bundle schema {got!r} (this runtime reads {BUNDLE_SCHEMA!r})")
    try:
        shared = [n for n in SHARED_GRAPHS if n in doc["graphs"]]
        if shared and len(shared) != len(SHARED_GRAPHS):
            missing = ", ".join(n for n in SHARED_GRAPHS if n not in shared)
            raise ModelError(f"{where}: graphs: {shared[0]} without {missing}")
        stream = [n for n in STREAM_GRAPHS if n in doc["graphs"]]
        if stream and (len(stream) != len(STREAM_GRAPHS) or not shared):
            need = [n for n in STREAM_GRAPHS if n not in stream] + ([] if shared else list(SHARED_GRAPHS))
            raise ModelError(f"{where}: graphs: {stream[0]} without {', '.join(need)}")
        names = [*GRAPHS, *shared, *stream]
        graphs = {name: _graph(name, doc["graphs"][name]) for name in names}
        m = Manifest(
            path=Path(path),
            agent_type=str(doc["agent_type"]),
            dt_s=float(doc["dt_s"]),
            horizons_s=tuple(float(h) for h in doc["horizons_s"]),
            future_steps=int(doc["future_steps"]),
            vectoriser=VectoriserConfig.from_dict(doc["vectoriser"]),
            goals=GoalConfig.from_dict(doc["goals"]),
            decode=DecodeConfig.from_dict(doc["decode"]),
            graphs=graphs,
            raw=doc,
        )
    except (KeyError, TypeError, ValueError) as e:
        raise ModelError(f"{where}: missing or malformed field {e}") from None
    if verify_hashes:
        for g in graphs.values():
            f = m.folder / g.file
            if not f.is_file():
                raise ModelError(f"{where}: graphs.{g.name}: file {g.file} is missing")
            digest = sha256_file(f)
            if digest != g.sha256:
                raise ModelError(
                    f"{f}: sha256 {digest[:12]}... does not match model.json ({g.sha256[:12]}...): the graph was "
                    "modified or corrupted; re-export the bundle"
                )
    return m


def _graph(name: str, d: dict[str, Any]) -> GraphSpec:
    return GraphSpec(
        name=name,
        file=str(d["file"]),
        sha256=str(d["sha256"]),
        opset=int(d["opset"]),
        inputs=tuple((str(i["name"]), str(i["dtype"])) for i in d["inputs"]),
        outputs=tuple((str(o["name"]), str(o["dtype"])) for o in d["outputs"]),
    )
