"""In-memory scene model. All coordinates are metres in one world frame, headings are radians.

Arrays are numpy; the dataclasses are frozen so a scene can be shared between targets and threads.
A :class:`Scene` may hold ground truth (states after ``current_index``); code that predicts reads
only :meth:`Scene.observed` or :meth:`Track.history`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Final

import numpy as np

SCENE_FORMAT: Final = "densetnt.scene/1"
AGENT_TYPES: Final = ("vehicle", "pedestrian", "cyclist", "other")
PREDICTED_TYPES: Final = AGENT_TYPES[:3]  # the types a model bundle is trained for ("other" is routed to one)
LANE_TYPES: Final = ("vehicle", "bike", "bus")
SIGNAL_STATES: Final = (
    "unknown",
    "arrow_stop",
    "arrow_caution",
    "arrow_go",
    "stop",
    "caution",
    "go",
    "flashing_stop",
    "flashing_caution",
)
STATE_FIELDS: Final = ("x", "y", "heading", "vx", "vy", "valid")
X, Y, HEADING, VX, VY, VALID = range(6)


@dataclass(frozen=True)
class Track:
    """One agent.

    states: (T, 6) float64, columns ``x, y, heading, vx, vy, valid`` (valid is 0.0 or 1.0).
    """

    id: str
    type: str
    length_m: float
    width_m: float
    states: np.ndarray

    @property
    def valid(self) -> np.ndarray:
        """(T,) bool."""
        return self.states[:, VALID] > 0.5

    def history(self, current_index: int) -> np.ndarray:
        """(current_index + 1, 6) float64: the observed states only."""
        return self.states[: current_index + 1]


@dataclass(frozen=True)
class Lane:
    """A lane centreline. centerline: (P, 2) float64, P >= 2, in driving order."""

    id: str
    centerline: np.ndarray
    type: str = "vehicle"
    predecessors: tuple[str, ...] = ()
    successors: tuple[str, ...] = ()
    left_neighbors: tuple[str, ...] = ()
    right_neighbors: tuple[str, ...] = ()
    is_intersection: bool = False
    width_m: float | None = None
    speed_limit_mps: float | None = None


@dataclass(frozen=True)
class Polyline:
    """A painted line or a road edge. points: (P, 2) float64."""

    id: str
    points: np.ndarray
    type: str = "unknown"


@dataclass(frozen=True)
class Polygon:
    """A crosswalk, drivable area or driveway outline. points: (P, 2) float64, not closed."""

    id: str
    points: np.ndarray


@dataclass(frozen=True)
class StopSign:
    """position: (2,) float64; lanes: ids of the lanes it controls."""

    id: str
    position: np.ndarray
    lanes: tuple[str, ...] = ()


@dataclass(frozen=True)
class SignalState:
    """Traffic-signal state of one lane at the current step. stop_point: (2,) float64 or None."""

    lane: str
    state: str
    stop_point: np.ndarray | None = None


@dataclass(frozen=True)
class MapData:
    lanes: tuple[Lane, ...] = ()
    road_lines: tuple[Polyline, ...] = ()
    road_edges: tuple[Polyline, ...] = ()
    crosswalks: tuple[Polygon, ...] = ()
    drivable_areas: tuple[Polygon, ...] = ()
    driveways: tuple[Polygon, ...] = ()
    stop_signs: tuple[StopSign, ...] = ()


@dataclass(frozen=True)
class Scene:
    """One scenario. Every track has the same number of steps T; step ``current_index`` is "now"."""

    scenario_id: str
    dt_s: float
    current_index: int
    tracks: tuple[Track, ...]
    targets: tuple[str, ...]
    map: MapData = field(default_factory=MapData)
    sdc: str | None = None
    signals: tuple[SignalState, ...] = ()
    source: str | None = None

    @property
    def num_steps(self) -> int:
        return int(self.tracks[0].states.shape[0]) if self.tracks else self.current_index + 1

    @property
    def has_future(self) -> bool:
        return self.num_steps > self.current_index + 1

    def track(self, track_id: str) -> Track:
        for t in self.tracks:
            if t.id == track_id:
                return t
        raise KeyError(track_id)

    def track_index(self) -> dict[str, int]:
        return {t.id: i for i, t in enumerate(self.tracks)}

    def observed(self) -> Scene:
        """The same scene with every state after ``current_index`` removed (what a deployed car sees)."""
        c = self.current_index + 1
        tracks = tuple(replace(t, states=t.states[:c].copy()) for t in self.tracks)
        return replace(self, tracks=tracks)
