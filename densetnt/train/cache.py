"""The preprocessed-sample cache: one ``.npz`` per scene file (no pickle) under ``<cache_dir>/<key>/``.

``key`` hashes the vectoriser, goal and horizon settings (:meth:`DataConfig.cache_key`), so changing any of them
uses a fresh folder. Each file records the source's size and mtime and is rebuilt when the source changes.
Files are written atomically, so concurrent writers (DataLoader workers, DDP ranks) never leave half a file.
"""

from __future__ import annotations

import hashlib
import os
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from densetnt.model.config import ModelConfig
from densetnt.train.config import DataConfig
from densetnt.train.samples import num_samples, scene_samples
from densetnt_rt.atomic import atomic_open
from densetnt_rt.readers.inputs import SCENE_SUFFIXES
from densetnt_rt.scene import load_scene


def find_scene_files(path: str | Path) -> list[Path]:
    """A scene file, or the scene files (``*.json``, ``*.json.gz``) of a directory tree, sorted."""
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise FileNotFoundError(f"{p}: no such file or directory")
    files = sorted(f for f in p.rglob("*") if f.is_file() and f.name.endswith(SCENE_SUFFIXES))
    if not files:
        raise FileNotFoundError(f"{p}: no scene files (*.json, *.json.gz)")
    return files


def cache_path(cache_dir: str | Path, key: str, scene_file: str | Path) -> Path:
    src = Path(scene_file).resolve()
    tag = hashlib.sha1(str(src).encode()).hexdigest()[:10]
    name = src.name.removesuffix(".gz").removesuffix(".json")
    return Path(cache_dir) / key / f"{name}-{tag}.npz"


def _stamp(scene_file: Path) -> np.ndarray:
    st = os.stat(scene_file)
    return np.array([st.st_size, st.st_mtime_ns], dtype=np.int64)


def ensure_cached(scene_file: str | Path, data: DataConfig, model: ModelConfig, cache_dir: str | Path) -> Path:
    """The scene's cache file, (re)built unless it exists and matches the source's size and mtime."""
    scene_file = Path(scene_file)
    path = cache_path(cache_dir, data.cache_key(model), scene_file)
    stamp = _stamp(scene_file)
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            if np.array_equal(z["source_stamp"], stamp):
                return path
    arrays = scene_samples(load_scene(scene_file), data, model)
    with atomic_open(path, "wb") as f:
        np.savez_compressed(f, source_stamp=stamp, **arrays)
    return path


def open_cached(path: Path):
    """A lazy read-only mapping of a cache file: each sample decompresses only its own members. Close it."""
    return np.load(path, allow_pickle=False)


def load_cached(
    scene_file: str | Path, data: DataConfig, model: ModelConfig, cache_dir: str | Path | None
) -> dict[str, np.ndarray]:
    """All of the scene's arrays, through the cache when ``cache_dir`` is given."""
    if cache_dir is None:
        return scene_samples(load_scene(scene_file), data, model)
    with open_cached(ensure_cached(scene_file, data, model, cache_dir)) as z:
        return {k: z[k] for k in z.files if k != "source_stamp"}


def _count(args: tuple) -> int:
    scene_file, data, model, cache_dir = args
    with open_cached(ensure_cached(scene_file, data, model, cache_dir)) as z:
        return num_samples(z)


def build_cache(
    files: list[Path], data: DataConfig, model: ModelConfig, cache_dir: str | Path, workers: int = 0
) -> list[int]:
    """Preprocess every file (in ``workers`` processes when > 1); returns the number of samples of each."""
    jobs = [(f, data, model, cache_dir) for f in files]
    if workers > 1 and len(files) > 1:
        with get_context("spawn").Pool(workers) as pool:
            return pool.map(_count, jobs, chunksize=max(1, len(jobs) // (4 * workers)))
    return [_count(j) for j in jobs]
