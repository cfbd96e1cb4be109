"""The target-centric frame: origin at the target's current position, its heading along +y."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TargetFrame:
    """origin: (2,) float64 world position; heading_rad: the target's heading in the world frame;
    submap_extra_m: how far this target's submap reaches beyond the circle's front (see VectoriserConfig)."""

    origin: np.ndarray
    heading_rad: float
    submap_extra_m: float = 0.0

    @property
    def rotation(self) -> np.ndarray:
        """(2, 2) float64 R with local = R @ (world - origin); R rotates the heading onto +y."""
        a = np.pi / 2 - self.heading_rad
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s], [s, c]])

    @property
    def axis_aligned(self) -> bool:
        """Whether the frame is the world's axes shifted (heading exactly +y, R the identity), as the scene
        lattice's frames are: its transforms are then a shift alone, equal to the product with R bit for bit."""
        return self.heading_rad == np.pi / 2

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) world points -> (..., 2) float64 local points."""
        pts = np.asarray(points, dtype=np.float64)
        if self.axis_aligned:
            return pts - self.origin
        return ((pts.reshape(-1, 2) - self.origin) @ self.rotation.T).reshape(pts.shape)  # one 2-D product

    def dir_to_local(self, vectors: np.ndarray) -> np.ndarray:
        """(..., 2) world directions (velocities) -> (..., 2) local directions."""
        v = np.asarray(vectors, dtype=np.float64)
        return (v.reshape(-1, 2) @ self.rotation.T).reshape(v.shape)

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) local points -> (..., 2) float64 world points."""
        pts = np.asarray(points, dtype=np.float64)
        if self.axis_aligned:
            return pts + self.origin
        return (pts.reshape(-1, 2) @ self.rotation + self.origin).reshape(pts.shape)

    def heading_to_local(self, heading_rad: np.ndarray) -> np.ndarray:
        return np.asarray(heading_rad) + (np.pi / 2 - self.heading_rad)
