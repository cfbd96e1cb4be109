"""One synthetic scene per seed: a road network, 9.1 s of simulated traffic, a tracker's view of it, targets."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from densetnt.synth.config import TARGET_TYPES, SynthConfig
from densetnt.synth.roads.world import World, build_world
from densetnt.synth.scene.crop import MapCropper, crop_signals
from densetnt.synth.scene.targets import choose_targets
from densetnt.synth.scene.transform import RigidMotion
from densetnt.synth.tracker.observe import Truth, observed_tracks, visibility
from densetnt.synth.traffic.agents import parked_vehicles
from densetnt.synth.traffic.clock import Clock
from densetnt.synth.traffic.planning import RouteIndex, index_roads
from densetnt.synth.traffic.population import mover_truths, parked_truths, walker_truths
from densetnt.synth.traffic.signals import NO_SIGNAL, SIGNAL_NAMES, lane_codes
from densetnt_rt.scene import Scene, SignalState, save_scene

MAP_SALT = 0x5EED
MAX_ATTEMPTS = 12
PARKED_RADIUS_M = 110.0
MID_BLOCK_SHARE = 0.5
# share of scenes whose SDC is one of the farther-driving half of the candidates: recorded SDCs drive with the
# flow, and the fast cars still tracked 8 s later are mostly the ones going its way (none oncoming in waymo_gd)
P_SDC_IN_FLOW = 0.5


@dataclass
class Site:
    """A road network with everything derived from it once: the route index, the world-frame map
    (randomly rotated and moved) and a cropper for it."""

    world: World
    ix: RouteIndex
    motion: RigidMotion
    cropper: MapCropper


_SITES: dict[tuple, Site] = {}


def generate_scene(seed: int, cfg: SynthConfig | None = None, target_type: str | None = None) -> Scene:
    """The scene of ``seed`` (same seed and config -> identical scene). With ``target_type`` at least one
    target has that type (vehicle, pedestrian or cyclist)."""
    cfg = cfg or SynthConfig()
    if target_type is not None and target_type not in TARGET_TYPES:
        raise ValueError(f"target_type must be one of {TARGET_TYPES}, got {target_type!r}")
    site = _site(seed, cfg)
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng(seed if attempt == 0 else [seed, attempt])
        scene = _attempt(site, seed, attempt, rng, cfg, target_type)
        if scene is not None:
            return scene
    raise RuntimeError(f"seed {seed}: no scene with a valid {target_type or 'any'} target in {MAX_ATTEMPTS} attempts")


def iter_scenes(
    seed: int, n: int | None, cfg: SynthConfig | None = None, target_type: str | None = None
) -> Iterator[Scene]:
    """Scenes of seeds seed, seed + 1, ... (``n`` of them, or forever when ``n`` is None)."""
    k = 0
    while n is None or k < n:
        yield generate_scene(seed + k, cfg, target_type)
        k += 1


def write_scenes(
    out_dir: str | Path, n: int, seed: int, cfg: SynthConfig | None = None, target_type: str | None = None
) -> list[Path]:
    """Write ``n`` scenes as ``synth-<seed>.json.gz`` files (atomic writes); returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, scene in enumerate(iter_scenes(seed, n, cfg, target_type)):
        path = out / f"synth-{seed + k:08d}.json.gz"
        save_scene(scene, path)
        paths.append(path)
    return paths


def _site(seed: int, cfg: SynthConfig) -> Site:
    """The road network of ``seed``'s map group (cached: consecutive seeds reuse it)."""
    group = cfg.map_seed if cfg.map_seed is not None else seed // cfg.scenes_per_map
    key = (group, cfg.map_seed is None, repr(cfg.map))
    if key not in _SITES:
        if len(_SITES) >= 4:
            _SITES.pop(next(iter(_SITES)))
        rng = np.random.default_rng([MAP_SALT, group, int(cfg.map_seed is None)])
        world = build_world(rng, cfg.map)
        motion = RigidMotion(float(rng.uniform(0, 2 * np.pi)), rng.uniform(-1, 1, 2) * cfg.map.world_offset_m)
        global_map = motion.map(world.net.to_map_data(cfg.map.emit_drivable_areas))
        _SITES[key] = Site(world, index_roads(world.net), motion, MapCropper(global_map))
    return _SITES[key]


def _attempt(
    site: Site, seed: int, attempt: int, rng: np.random.Generator, cfg: SynthConfig, target_type: str | None
) -> Scene | None:
    world, o, t = site.world, cfg.observe, cfg.traffic
    clock = Clock.make(t.warmup_s, t.sim_dt_s, o.dt_s, o.num_steps)
    focus = _focus(world, rng)
    codes = lane_codes(world.net, clock.sim)
    walkers = walker_truths(world, site.ix, rng, cfg, focus, clock, target_type)
    parked = parked_vehicles(world.net, rng, cfg.traffic, focus, PARKED_RADIUS_M)
    movers, parked = mover_truths(world, site.ix, rng, cfg, focus, clock, codes, walkers, target_type, parked)
    truth = _renumber(rng, movers + walkers.truths + parked_truths(parked, o.num_steps))
    sdc = _choose_sdc(rng, truth, focus, o.current_index)
    if sdc is None:
        return None
    tracks = observed_tracks(rng, o, truth, visibility(rng, o, truth, sdc))
    static = {tr.id for tr in truth if tr.parked}
    targets = choose_targets(rng, tracks, o.current_index, truth[sdc].id, cfg.targets, target_type, static)
    if not targets:
        return None
    path = site.motion.points(truth[sdc].xy[:: max(1, o.num_steps // 4)])  # the map covers the SDC's drive
    map_data = site.cropper(path, float(rng.uniform(*cfg.map.crop_radius_m)))
    now = lane_codes(world.net, clock.rec[o.current_index : o.current_index + 1])[0]
    signals = crop_signals(_signals(world, site.motion, now, rng), map_data)
    return Scene(
        scenario_id=f"synth-{seed:08d}" + (f"-{attempt}" if attempt else ""),
        dt_s=o.dt_s,
        current_index=o.current_index,
        tracks=tuple(site.motion.track(tr) for tr in tracks),
        targets=targets,
        map=map_data,
        sdc=truth[sdc].id,
        signals=signals,
        source=f"synth:{world.layout.name}",
    )


def _focus(world: World, rng: np.random.Generator) -> np.ndarray:
    """Where this scene's traffic centres: a junction give or take a few metres, or (MID_BLOCK_SHARE of
    scenes, as in recorded segments) a point mid-block on a road lane well away from its ends."""
    nodes = world.net.node_centers
    if rng.random() < MID_BLOCK_SHARE:
        pts = _mid_block_points(world)
        if len(pts):
            return pts[int(rng.integers(len(pts)))] + rng.normal(0.0, 3.0, 2)
    base = nodes[int(rng.integers(len(nodes)))] if nodes else np.zeros(2)
    return base + rng.normal(0.0, 12.0, 2)


def _mid_block_points(world: World) -> np.ndarray:
    """(P, 2) points on road (non-junction) vehicle lanes 30-90 m from the nearest junction centre: mid-block,
    but not out at the network's edge where the roads end."""
    nodes = np.asarray(world.net.node_centers, dtype=np.float64).reshape(-1, 2)
    lanes = [ln.centerline[::5] for ln in world.net.lanes if ln.type == "vehicle" and not ln.is_intersection]
    pts = np.concatenate(lanes) if lanes and len(nodes) else np.zeros((0, 2))
    if len(pts):
        d = np.sqrt(((pts[:, None, :] - nodes[None]) ** 2).sum(-1)).min(axis=1)
        pts = pts[(d > 30.0) & (d < 90.0)]
    return pts


def _choose_sdc(rng: np.random.Generator, truth: list[Truth], focus: np.ndarray, current: int) -> int | None:
    """A vehicle present all scene long near the focus, usually a moving one."""
    cands = [
        i
        for i, t in enumerate(truth)
        if t.type == "vehicle" and not t.parked and t.alive.all() and np.hypot(*(t.xy[current] - focus)) < 60.0
    ]
    if not cands:
        return None
    drive_m = {i: float(np.hypot(*(truth[i].xy[-1] - truth[i].xy[0]))) for i in cands}  # start to end of scene
    moving = [i for i in cands if drive_m[i] > 5.0]
    pool = moving if moving and rng.random() < 0.9 else cands
    if len(pool) > 1 and rng.random() < P_SDC_IN_FLOW:
        median_m = np.median([drive_m[i] for i in pool])
        pool = [i for i in pool if drive_m[i] >= median_m]
    return pool[int(rng.integers(len(pool)))]


def _renumber(rng: np.random.Generator, truth: list[Truth]) -> list[Truth]:
    """Track ids like a tracker's: increasing integers with gaps, from a random start."""
    ids = int(rng.integers(1, 4000)) + np.cumsum(rng.integers(1, 4, len(truth)))
    return [replace(t, id=str(int(i))) for t, i in zip(truth, ids)]


def _signals(world: World, motion: RigidMotion, codes: np.ndarray, rng: np.random.Generator) -> tuple[SignalState, ...]:
    """The state of every signal-controlled lane now; stop points at the lane starts (stop lines)."""
    out = []
    for lane in world.net.lanes:
        code = int(codes[lane.index])
        if code == NO_SIGNAL:
            continue
        name = SIGNAL_NAMES[code] if rng.random() > 0.03 else "unknown"
        out.append(SignalState(lane.id, name, motion.points(lane.centerline[0])))
    return tuple(out)
