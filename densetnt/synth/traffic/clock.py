"""Simulation time vs recorded time: the world is simulated at a coarser step from the start of the warm-up
and resampled (linear interpolation) to the 10 Hz steps a scene records."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Clock:
    """sim: (S,) simulated times (s, from -warmup); rec: (T,) recorded times (s, from 0)."""

    sim: np.ndarray
    rec: np.ndarray

    @classmethod
    def make(cls, warmup_s: float, sim_dt_s: float, rec_dt_s: float, steps: int) -> Clock:
        rec = np.arange(steps) * rec_dt_s
        n = int(np.ceil((rec[-1] + warmup_s) / sim_dt_s - 1e-9)) + 1
        return cls(rec[-1] - sim_dt_s * np.arange(n)[::-1], rec)

    @property
    def sim_dt_s(self) -> float:
        return float(self.sim[1] - self.sim[0])

    def _weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos = (self.rec - self.sim[0]) / self.sim_dt_s
        i0 = np.clip(np.floor(pos + 1e-9).astype(np.int64), 0, len(self.sim) - 1)
        i1 = np.minimum(i0 + 1, len(self.sim) - 1)
        return i0, i1, np.clip(pos - i0, 0.0, 1.0)

    def resample(self, x: np.ndarray) -> np.ndarray:
        """(S, ...) values at the simulated times -> (T, ...) at the recorded times."""
        i0, i1, f = self._weights()
        f = f.reshape((-1,) + (1,) * (x.ndim - 1))
        return x[i0] * (1.0 - f) + x[i1] * f

    def resample_mask(self, x: np.ndarray) -> np.ndarray:
        """(S, ...) bool -> (T, ...): true where both neighbouring simulated steps are."""
        i0, i1, _ = self._weights()
        return x[i0] & x[i1]
