"""``Predictor``: scene in, K world-frame trajectories per target out. Vectorise, sample goals, run the graphs
with the three-stage decoding, transform back. Targets are routed to the bundle of their agent type and the
targets of one type share the vectoriser's map work, then go through the graphs one at a time (decode), or,
with ``target_threads`` > 1, several at a time on that many threads (each graph call then single-threaded)."""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from densetnt_rt.backend import DEFAULT_HORIZONS_S, Backend, shares_context, streams_map
from densetnt_rt.errors import InputError, ModelError
from densetnt_rt.goals import GoalBatch, GoalConfig, sample_goals
from densetnt_rt.model.manifest import Manifest
from densetnt_rt.pipeline import DecodeConfig, decode, encode_rows, encode_scene
from densetnt_rt.pipeline.map_stream import KEEP_FRAMES, MapStore
from densetnt_rt.pipeline.shared_context import TargetCells
from densetnt_rt.scene import Scene
from densetnt_rt.scene.model import HEADING, VALID, VX, X, Y
from densetnt_rt.scene.resample import resample_observed
from densetnt_rt.timing import NO_TIMER
from densetnt_rt.vectorise import VectoriserConfig, prepare_scene, vectorise_targets
from densetnt_rt.vectorise.frame import TargetFrame
from densetnt_rt.vectorise.prepared import MapGeometry, map_geometry
from densetnt_rt.vectorise.scene_row import scene_row

# a shared-goal-context model shares the scene's cell contexts from this many targets on; a lone target has nothing
# to share, and its own calls (each cut to the elements near its candidates) are cheaper than tiles
SHARE_CONTEXT_FROM_TARGETS = 2
DT_TOLERANCE = 0.02  # relative difference between a scene's step and the model's that is predicted as is
FALLBACK_ROUTE = {"other": "vehicle", "cyclist": "vehicle", "pedestrian": "vehicle"}


@dataclass(frozen=True)
class Task:
    """A unit of prediction work. run(lanes) -> its targets' predictions (lanes: it runs beside others, on a lane
    backend); cost: what it is expected to take, relative to the others (its targets' speed in m/s: a faster
    target's submap reaches farther ahead and more of its goal candidates are reachable, so it scores more)."""

    run: Callable[[bool], list[TargetPrediction]]
    cost: float = 0.0


@dataclass(frozen=True)
class ModelSpec:
    """One agent type's model: a backend plus the configs the graphs were trained with."""

    agent_type: str
    backend: Backend
    vectoriser: VectoriserConfig
    goals: GoalConfig
    decode: DecodeConfig
    dt_s: float
    future_steps: int
    info: Mapping
    horizons_s: tuple[float, ...] = DEFAULT_HORIZONS_S
    goal_radius_m: float = 0.0  # a scene model's goal-to-map radius: each call gets only the elements near its goals
    map_only: bool = False  # model.map_context "map": its goals read the map elements only
    # the same model for calls made side by side from several threads (single-threaded sessions); None: backend
    lane_backend: Backend | None = None

    @classmethod
    def from_manifest(cls, m: Manifest, backend: Backend, lane_backend: Backend | None = None) -> ModelSpec:
        """The spec of bundle manifest ``m`` running on ``backend`` (and ``lane_backend`` side by side)."""
        return cls(
            agent_type=m.agent_type,
            backend=backend,
            lane_backend=lane_backend,
            vectoriser=m.vectoriser,
            goals=m.goals,
            decode=m.decode,
            dt_s=m.dt_s,
            future_steps=m.future_steps,
            info=m.raw,
            horizons_s=m.horizons_s,
            goal_radius_m=float(m.raw.get("model", {}).get("goal_radius_m", 0.0)),
            map_only=m.raw.get("model", {}).get("map_context", "joint") == "map",
        )


@dataclass(frozen=True)
class TargetPrediction:
    """probabilities: (K,) float64; trajectories: (K, T, 2) float64 world; goals: (K, 3, 2) float64 world (the
    3 s, 5 s and 8 s goals of each mode); candidates: (G, 2) float64 world dense goals and heatmap (G,) their
    marginal 8 s probability; model: the agent type of the bundle used; fallback: no map goal was found."""

    track_id: str
    agent_type: str
    model: str
    probabilities: np.ndarray
    trajectories: np.ndarray
    goals: np.ndarray
    candidates: np.ndarray
    heatmap: np.ndarray
    fallback: bool


class Predictor:
    """``share_scene``: a scene model (polyline frames) encodes the union of its targets' submaps once (default);
    False encodes each target's own submap, as in training (slower; the two differ only through the context the
    global graph gives polylines within its radius of a submap's edge, and, for a shared-goal-context model with two
    or more targets, through the elements a goal cell near a submap's edge attends to). ``batched``: the targets of a model go
    through each graph call together, padded to the largest, a shared-goal-context model's reading one context
    cache (else one call per target; the same predictions: at 8 s a target leaves the calls once settled).
    ``target_threads`` > 1: the targets of a model are predicted that many at a time, each on its own thread
    with its model's ``lane_backend`` (a lone target still gets the multi-threaded ``backend``); the results are
    those of one target after another on the lane backend."""

    def __init__(
        self,
        models: Mapping[str, ModelSpec],
        k: int | None = None,
        share_scene: bool = True,
        batched: bool = False,
        target_threads: int = 1,
    ) -> None:
        if not models:
            raise ModelError("no model given")
        if target_threads < 1:
            raise ModelError(f"target_threads must be >= 1, got {target_threads}")
        self.models = dict(models)
        self.k = k
        self.share_scene = share_scene
        self.batched = batched
        self.target_threads = target_threads
        self._pool: ThreadPoolExecutor | None = None
        self._pool_lock = threading.Lock()
        self.timer = NO_TIMER  # a StageTimer here collects the time of each step (the latency benchmark)

    @classmethod
    def load(
        cls, path: str | Path | None = None, threads: int = 2, k: int | None = None, provider: str = "cpu"
    ) -> Predictor:
        """Load a bundle or a pack (default: the pack shipped with the runtime), checking every manifest.
        ``threads``: CPU threads; one target runs its graphs on that many onnxruntime threads, several targets
        run side by side on that many threads (single-threaded sessions; CPU provider only).
        ``provider``: the onnxruntime execution provider (``cpu``, ``cuda``, ... or a full provider name)."""
        from densetnt_rt.model.ort_backend import OrtBackend
        from densetnt_rt.model.pack import default_pack, find_manifests

        lanes = threads > 1 and provider == "cpu"
        models = {}
        for m in find_manifests(Path(path) if path is not None else default_pack()):
            lane = OrtBackend(m, 1, provider) if lanes else None
            models[m.agent_type] = ModelSpec.from_manifest(m, OrtBackend(m, threads, provider), lane)
        return cls(models, k=k, target_threads=threads if lanes else 1)

    def route(self, agent_type: str) -> ModelSpec:
        if agent_type in self.models:
            return self.models[agent_type]
        alt = FALLBACK_ROUTE.get(agent_type)
        if alt in self.models:
            return self.models[alt]
        return next(iter(self.models.values()))

    def predict(
        self,
        scene: Scene,
        name: str = "<scene>",
        maps: dict[VectoriserConfig, MapGeometry] | None = None,
        stores: dict[str, MapStore] | None = None,
    ) -> list[TargetPrediction]:
        """Predict every target of ``scene`` (future states, if any, are never read). ``maps``: the resampled
        map of ``scene.map`` per vectoriser config, filled and reused across calls (:class:`StreamingPredictor`);
        ``stores``: per model (agent type) the kept map encodings and goal contexts of a ``map_context: map``
        model, filled and reused the same way (with ``maps``)."""
        _check_targets(scene, name)
        observed = scene.observed()
        groups: dict[str, list[str]] = {}
        for tid in observed.targets:
            groups.setdefault(self.route(observed.track(tid).type).agent_type, []).append(tid)
        tasks: list[Task] = []
        for model_type, ids in groups.items():
            spec = self.models[model_type]
            at_rate = at_model_rate(observed, spec.dt_s)
            store = None
            if stores is not None and maps is not None and streams_map(spec.backend):
                store = stores.setdefault(model_type, MapStore())
            tasks += self._group_tasks(at_rate, spec, ids, maps, store)
        out = {p.track_id: p for preds in self._run(tasks) for p in preds}
        return [out[t] for t in observed.targets]

    def _run(self, tasks: list[Task]) -> list[list[TargetPrediction]]:
        """Every task's predictions, in order: side by side on the lane backends when there are several tasks and
        ``target_threads`` > 1 (taken costliest first), else one after another on the models' own backends."""
        if self.target_threads > 1 and len(tasks) > 1:
            with self._pool_lock:  # predict() may itself be called from several threads
                if self._pool is None:
                    self._pool = ThreadPoolExecutor(self.target_threads, thread_name_prefix="densetnt-target")
            # costliest first, so that no thread is left with a long task while the others have run out of work
            order = sorted(range(len(tasks)), key=lambda i: -tasks[i].cost)
            done = dict(zip(order, self._pool.map(lambda i: tasks[i].run(True), order)))
            return [done[i] for i in range(len(tasks))]
        return [task.run(False) for task in tasks]

    def _group_tasks(
        self,
        scene: Scene,
        spec: ModelSpec,
        ids: list[str],
        maps: dict[VectoriserConfig, MapGeometry] | None,
        store: MapStore | None = None,
    ) -> list[Task]:
        """The map work of one model's targets (shared), then one task per target: a target-frame model
        vectorises, samples, encodes and decodes each target on its own; a scene model (polyline frames) encodes
        the union of the targets' submaps once first (:meth:`_shared_tasks`)."""
        timer = self.timer
        with timer.stage("vectorise"):
            geometry = None
            if maps is not None:
                geometry = maps.get(spec.vectoriser)
                if geometry is None:
                    geometry = maps[spec.vectoriser] = map_geometry(scene, spec.vectoriser)
            prepared = prepare_scene(scene, spec.vectoriser, ids, geometry)
        rows = [prepared.agent_ids.index(t) for t in ids]
        velocity = target_velocities(prepared.hist[rows, -1])  # (B, 2) in the target frames
        speed = np.linalg.norm(prepared.hist[rows, -1, VX : VX + 2], axis=1)
        cfg = spec.decode if self.k is None else _with_k(spec.decode, self.k)
        shared = spec.vectoriser.frame == "polyline" and self.share_scene
        if shared or self.batched:
            return self._shared_tasks(scene, prepared, spec, ids, (speed, velocity), cfg, shared, store)

        def task(b: int) -> Task:
            def run(lanes: bool) -> list[TargetPrediction]:
                backend = _backend(spec, lanes)
                with timer.stage("vectorise"):
                    vb = vectorise_targets(prepared, [ids[b]])
                with timer.stage("goal sampling"):
                    gb = sample_goals(prepared, [ids[b]], spec.goals)
                encoded = encode_rows(backend, vb, timer, spec.goal_radius_m, spec.map_only)
                one_v = velocity[b : b + 1]
                dec = decode(
                    backend, None, gb, speed[b : b + 1], cfg, timer, spec.horizons_s, encoded, velocity_mps=one_v
                )
                with timer.stage("back-transform"):
                    return self._to_world(scene, spec, [ids[b]], vb.frames, gb, dec)

            return Task(run, float(speed[b]))

        return [task(b) for b in range(len(ids))]

    def _shared_tasks(
        self, scene: Scene, prepared, spec: ModelSpec, ids: list[str], motion, cfg, shared: bool, store=None
    ) -> list[Task]:
        """The targets vectorised and sampled as one batch and, for a scene model (``shared``), encoded once; then
        one decoding task per target, or (``batched``) one task for all of them in one padded call per graph."""
        timer = self.timer
        speed, velocity = motion  # (B,) m/s, (B, 2) m/s in the target frames
        with timer.stage("vectorise"):
            if shared:
                row = scene_row(prepared, ids)
                frames = row.frames
            else:
                vb = vectorise_targets(prepared, ids)
                frames = vb.frames
        with timer.stage("goal sampling"):
            gb = sample_goals(prepared, ids, spec.goals)
        if shared:
            stream = None
            if store is not None and prepared.seg_ids is not None:
                stream = (store, prepared)
            cells = None
            # a stream's kept contexts pay even for one target; a lone cold target keeps its own calls
            many = len(ids) >= SHARE_CONTEXT_FROM_TARGETS or stream is not None
            lattice = spec.goals.lattice == "scene" and spec.goals.mode == "dense"
            if shares_context(spec.backend) and lattice and many:
                cells = _target_cells(gb, frames)
            encoded = encode_scene(
                spec.backend, row, timer, spec.goal_radius_m, cells, spec.goals.spacing_m, spec.map_only, stream
            )
        else:
            encoded = encode_rows(spec.backend, vb, timer, spec.goal_radius_m, spec.map_only)
        if self.batched:

            def run_all(lanes: bool) -> list[TargetPrediction]:
                h = spec.horizons_s
                backend = _backend(spec, lanes)
                dec = decode(backend, None, gb, speed, cfg, timer, h, encoded, batched=True, velocity_mps=velocity)
                with timer.stage("back-transform"):
                    return self._to_world(scene, spec, ids, frames, gb, dec)

            return [Task(run_all, float(speed.sum()))]

        def task(b: int) -> Task:
            def run(lanes: bool) -> list[TargetPrediction]:
                g, one = gb.take(b), encoded[b : b + 1]
                v, h = velocity[b : b + 1], spec.horizons_s
                dec = decode(_backend(spec, lanes), None, g, speed[b : b + 1], cfg, timer, h, one, velocity_mps=v)
                with timer.stage("back-transform"):
                    return self._to_world(scene, spec, [ids[b]], frames[b : b + 1], g, dec)

            return Task(run, float(speed[b]))

        return [task(b) for b in range(len(ids))]

    @staticmethod
    def _to_world(scene: Scene, spec: ModelSpec, ids: list[str], frames, gb, dec) -> list[TargetPrediction]:
        preds = []
        for b, tid in enumerate(ids):
            frame = frames[b]
            cand = gb.row(b).astype(np.float64)
            preds.append(
                TargetPrediction(
                    track_id=tid,
                    agent_type=scene.track(tid).type,
                    model=spec.agent_type,
                    probabilities=dec.probabilities[b],
                    trajectories=frame.to_world(dec.trajectories[b].astype(np.float64)),
                    goals=frame.to_world(dec.goal_sets[b]),
                    candidates=frame.to_world(cand),
                    heatmap=dec.heatmap[b, gb.mask[b]],
                    fallback=bool(gb.fallback[b]),
                )
            )
        return preds


class StreamingPredictor:
    """A :class:`Predictor` for successive frames of one scene (a tracker's output at 10 Hz): while each frame's
    ``scene.map`` is the same object as the previous frame's, the map is resampled and segmented once and reused
    (per vectoriser config); a new map object starts over. The predictions equal ``predictor.predict(frame)``.
    A ``map_context: map`` model (map polylines see the map alone) also keeps each map segment's encoding and
    each goal cell's context (:mod:`~densetnt_rt.pipeline.map_stream`), so the next frame encodes only its agents
    and the segments and cells new to it; its predictions then equal a cold frame's to float tolerance near the
    targets (tests/export/test_map_stream.py). A kept segment or cell that no frame used for ``keep_frames``
    frames is dropped, so a long drive does not grow the store without bound.

    ``StreamingPredictor(Predictor.load()).predict(frame)`` per frame.
    """

    def __init__(self, predictor: Predictor, keep_frames: int = KEEP_FRAMES) -> None:
        if keep_frames < 1:
            raise ModelError(f"keep_frames must be >= 1, got {keep_frames}")
        self.predictor, self.keep_frames = predictor, keep_frames
        self._map: object | None = None
        self._maps: dict[VectoriserConfig, MapGeometry] = {}
        self.stores: dict[str, MapStore] = {}

    def predict(self, scene: Scene, name: str = "<frame>") -> list[TargetPrediction]:
        if scene.map is not self._map:
            self._map, self._maps, self.stores = scene.map, {}, {}
        try:
            return self.predictor.predict(scene, name, self._maps, self.stores)
        finally:
            for store in self.stores.values():
                store.commit(self.keep_frames)


def _backend(spec: ModelSpec, lanes: bool) -> Backend:
    """The backend a task runs on: the lane backend when tasks run side by side (and the model has one)."""
    return spec.lane_backend if lanes and spec.lane_backend is not None else spec.backend


def _with_k(cfg: DecodeConfig, k: int) -> DecodeConfig:
    return replace(cfg, k=k)


def off_rate(scene: Scene, dt_s: float) -> bool:
    """Whether ``scene``'s step differs from ``dt_s`` (beyond float noise) though within :data:`DT_TOLERANCE`."""
    return 1e-6 < abs(scene.dt_s - dt_s) <= DT_TOLERANCE * dt_s


def other_rate(scene: Scene, dt_s: float) -> bool:
    """Whether ``scene``'s step differs from ``dt_s`` by more than :data:`DT_TOLERANCE` (it is resampled)."""
    return abs(scene.dt_s - dt_s) > DT_TOLERANCE * dt_s


def _check_targets(scene: Scene, name: str) -> None:
    """Every target is a track observed at the current step with a finite position and heading (an in-memory scene
    is not validated like a scene file; the loader's wording)."""
    index, c = scene.track_index(), scene.current_index
    for i, tid in enumerate(scene.targets):
        if tid not in index:
            raise InputError(name, f"targets[{i}]", f"{tid!r} is not the id of a track")
        now = scene.tracks[index[tid]].states[c]
        if now[VALID] < 0.5 or not np.isfinite(now[[X, Y, HEADING]]).all():
            raise InputError(name, f"targets[{i}]", f"track {tid!r} has no valid state at current_index {c}")


def at_model_rate(scene: Scene, dt_s: float) -> Scene:
    """``scene`` (observed steps only) at the model's step ``dt_s``. Recorded timestamps jitter (a Waymo scenario's
    mean step can be 0.0995 s): a step within DT_TOLERANCE of the model's is predicted as if it were the model's;
    another rate (a 5 or 20 Hz tracker) is resampled to it (:func:`~densetnt_rt.scene.resample.resample_observed`),
    and the predictions are then at the model's rate."""
    if other_rate(scene, dt_s):
        return resample_observed(scene, dt_s)
    return replace(scene, dt_s=dt_s) if off_rate(scene, dt_s) else scene


def _target_cells(gb: GoalBatch, frames) -> list[TargetCells] | None:
    """Each target's candidates as the shared goal context reads them (None without lattice cells)."""
    if gb.cells is None or gb.on_lattice is None:
        return None
    out = []
    for b, frame in enumerate(frames):
        real = np.flatnonzero(gb.mask[b])
        on = np.take(gb.on_lattice[b], real)
        off = np.take(real, np.flatnonzero(~on))  # the candidates off the lattice (its own position), in order
        off_world = frame.to_world(np.take(gb.points[b], off, axis=0).astype(np.float64))
        out.append(TargetCells(np.take(gb.cells[b], real, axis=0), on, off_world))
    return out


def target_velocities(now: np.ndarray) -> np.ndarray:
    """(B, 2) float64 each target's velocity in its own frame (:class:`TargetFrame`: heading along +y): now
    (B, 6) its current states (``x, y, heading, vx, vy, valid``, world frame)."""
    return np.array([TargetFrame(st[:2], float(st[HEADING])).dir_to_local(st[VX : VX + 2]) for st in now]).reshape(
        -1, 2
    )
