"""The road network being built: lanes with their links and the simulation facts the map format has no field for.

Lanes are addressed by integer index during the build and the simulation; ``to_map_data`` turns the
network into the frozen :class:`~densetnt_rt.scene.MapData` with string ids, like real maps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from densetnt.synth.roads.geometry import arc_length
from densetnt_rt.scene import Lane, MapData, Polygon, Polyline, StopSign

# junction entry control of a connector lane
CONTROL_NONE, CONTROL_SIGNAL, CONTROL_STOP, CONTROL_YIELD = 0, 1, 2, 3


@dataclass
class LaneBuild:
    """One lane segment. centerline: (P, 2) float64 in driving order.

    ``road``/``direction``/``slot``/``k0`` tie a road lane to its road's reference samples (slot 0 is the
    innermost lane, -1 a turn pocket, -2 a bike lane); lanes of one road direction that start at the same
    ``k0`` have the same number of points, which is what lane changes blend between.
    """

    index: int
    id: str
    centerline: np.ndarray
    width_m: float
    speed_limit_mps: float
    type: str = "vehicle"
    is_intersection: bool = False
    predecessors: list[int] = field(default_factory=list)
    successors: list[int] = field(default_factory=list)
    left: list[int] = field(default_factory=list)
    right: list[int] = field(default_factory=list)
    road: int = -1
    direction: int = 0
    slot: int = 0
    k0: int = 0
    turn: str = ""
    node: int = -1
    control: int = CONTROL_NONE
    priority: int = 2
    signal_group: int = -1
    s_cum: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.s_cum = arc_length(self.centerline)

    @property
    def length_m(self) -> float:
        return float(self.s_cum[-1])


@dataclass
class Walkway:
    """A pedestrian path between two walk nodes. points: (P, 2). ``crosswalk`` >= 0 on a crossing."""

    points: np.ndarray
    a: int
    b: int
    crosswalk: int = -1
    node: int = -1
    arm_group: int = -1


@dataclass
class Crossing:
    """Where a lane crosses a pedestrian path: lane index, arc length on the lane, point (2,), crosswalk."""

    lane: int
    s_m: float
    point: np.ndarray
    crosswalk: int


@dataclass
class ParkingSpot:
    """A place for a parked vehicle: position (2,), heading, and whether it lies in a driveway polygon."""

    position: np.ndarray
    heading: float
    in_driveway: bool
    max_length_m: float = 6.0


@dataclass
class RoadNetwork:
    lanes: list[LaneBuild] = field(default_factory=list)
    road_lines: list[Polyline] = field(default_factory=list)
    road_edges: list[Polyline] = field(default_factory=list)
    crosswalks: list[Polygon] = field(default_factory=list)
    drivable_areas: list[Polygon] = field(default_factory=list)
    driveways: list[Polygon] = field(default_factory=list)
    stop_signs: list[StopSign] = field(default_factory=list)
    walkways: list[Walkway] = field(default_factory=list)
    sidewalk_pairs: list[tuple[int, int, int]] = field(default_factory=list)  # (right walkway, left walkway, road)
    walk_nodes: list[np.ndarray] = field(default_factory=list)
    crossings: list[Crossing] = field(default_factory=list)
    parking: list[ParkingSpot] = field(default_factory=list)
    signal_plans: dict[int, object] = field(default_factory=dict)
    node_centers: list[np.ndarray] = field(default_factory=list)
    by_slot: dict[tuple[int, int, int, int], int] = field(default_factory=dict)
    next_id: int = 100

    def new_id(self) -> str:
        self.next_id += 1 + (self.next_id * 7919) % 3
        return str(self.next_id)

    def add_lane(self, centerline: np.ndarray, width_m: float, speed_limit_mps: float, **kw) -> LaneBuild:
        lane = LaneBuild(len(self.lanes), self.new_id(), centerline, width_m, speed_limit_mps, **kw)
        self.lanes.append(lane)
        return lane

    def link(self, a: int, b: int) -> None:
        """Make lane b a successor of lane a."""
        if b not in self.lanes[a].successors:
            self.lanes[a].successors.append(b)
            self.lanes[b].predecessors.append(a)

    def add_walk_node(self, xy: np.ndarray, tol_m: float = 0.3) -> int:
        for i, p in enumerate(self.walk_nodes):
            if abs(p[0] - xy[0]) < tol_m and abs(p[1] - xy[1]) < tol_m:
                return i
        self.walk_nodes.append(np.asarray(xy, dtype=np.float64))
        return len(self.walk_nodes) - 1

    def add_walkway(self, points: np.ndarray, **kw) -> None:
        if len(points) < 2 or arc_length(points)[-1] < 0.5:
            return
        a, b = self.add_walk_node(points[0]), self.add_walk_node(points[-1])
        self.walkways.append(Walkway(points, a, b, **kw))

    def add_polyline(self, kind: str, points: np.ndarray, line_type: str) -> None:
        if len(points) < 2:
            return
        target = self.road_edges if kind == "edge" else self.road_lines
        target.append(Polyline(self.new_id(), points, line_type))

    def add_polygon(self, kind: str, points: np.ndarray) -> int:
        target = {"crosswalk": self.crosswalks, "drivable": self.drivable_areas, "driveway": self.driveways}[kind]
        target.append(Polygon(self.new_id(), np.asarray(points, dtype=np.float64)))
        return len(target) - 1

    def to_map_data(self, emit_drivable_areas: bool = True) -> MapData:
        ids = [lane.id for lane in self.lanes]

        def names(xs: list[int]) -> tuple[str, ...]:
            return tuple(ids[i] for i in xs)

        lanes = tuple(
            Lane(
                id=ln.id,
                centerline=ln.centerline,
                type=ln.type,
                predecessors=names(ln.predecessors),
                successors=names(ln.successors),
                left_neighbors=names(ln.left),
                right_neighbors=names(ln.right),
                is_intersection=ln.is_intersection,
                width_m=float(ln.width_m),
                speed_limit_mps=float(ln.speed_limit_mps),
            )
            for ln in self.lanes
        )
        return MapData(
            lanes=lanes,
            road_lines=tuple(self.road_lines),
            road_edges=tuple(self.road_edges),
            crosswalks=tuple(self.crosswalks),
            drivable_areas=tuple(self.drivable_areas) if emit_drivable_areas else (),
            driveways=tuple(self.driveways),
            stop_signs=tuple(self.stop_signs),
        )
