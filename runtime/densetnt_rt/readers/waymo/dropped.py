"""Counts of what converting Waymo scenarios left out or filled in, so that nothing is dropped silently."""

from __future__ import annotations

from dataclasses import dataclass, fields


@dataclass
class Dropped:
    """One count per kind of thing left out (or, for ``tracks_with_default_size``, filled in)."""

    speed_bumps: int = 0  # not part of the scene format
    lanes_under_2_points: int = 0
    road_lines_under_2_points: int = 0
    road_edges_under_2_points: int = 0
    crosswalks_under_3_points: int = 0
    driveways_under_3_points: int = 0
    stop_signs_without_position: int = 0
    empty_map_features: int = 0  # no feature_data set
    dangling_lane_references: int = 0  # lane ids named by lanes or stop signs that are not lanes of the map
    tracks_with_default_size: int = 0  # no valid state with a positive size

    def count(self, kind: str, n: int = 1) -> None:
        setattr(self, kind, getattr(self, kind) + n)

    def add(self, other: Dropped) -> None:
        for f in fields(self):
            self.count(f.name, getattr(other, f.name))

    def total(self) -> int:
        return sum(getattr(self, f.name) for f in fields(self))

    def describe(self) -> str:
        """One line, e.g. ``"3 speed_bumps, 1 lanes_under_2_points"``, or ``"nothing"``."""
        parts = [f"{getattr(self, f.name)} {f.name}" for f in fields(self) if getattr(self, f.name)]
        return ", ".join(parts) if parts else "nothing"
