"""The map elements a graph call can attend to: a scene model's goal-to-map attention ignores elements farther
than its radius from a goal, so a call needs only the elements near its goals. Cutting the rest is exact (the
graph masks them anyway) and shrinks the (goals x elements) products to the neighbourhood of the goals."""

from __future__ import annotations

import numpy as np


def near_elements(points: np.ndarray, element_xy: np.ndarray, radius_m: float) -> np.ndarray:
    """(P,) bool: elements (``element_xy`` (P, 2)) that may lie within ``radius_m`` of one of ``points`` (N, 2).

    A superset, by cells of ``radius_m``: an element within the radius of a point is in the point's cell or in
    one of the 8 around it, so every element whose cell neighbours an occupied cell is kept."""
    if len(points) == 0:
        return np.zeros(len(element_xy), dtype=bool)
    cells = np.floor(np.asarray(points, np.float64) / radius_m).astype(np.int64)
    cx, cy = cells[:, 0], cells[:, 1]
    x0, y0 = cx.min() - 1, cy.min() - 1
    w, h = int(cx.max() - x0 + 2), int(cy.max() - y0 + 2)
    grid = np.zeros((w, h), dtype=bool)
    grid[cx - x0, cy - y0] = True
    grown = np.zeros((w + 2, h + 2), dtype=bool)  # grown[i + 1, j + 1]: cell (i, j) or a neighbour is occupied
    for dx in (0, 1, 2):
        for dy in (0, 1, 2):
            grown[dx : dx + w, dy : dy + h] |= grid
    e = np.floor(np.asarray(element_xy, np.float64) / radius_m).astype(np.int64)
    ex, ey = e[:, 0] - x0 + 1, e[:, 1] - y0 + 1
    inside = (ex >= 0) & (ex < w + 2) & (ey >= 0) & (ey < h + 2)
    out = np.zeros(len(e), dtype=bool)
    out[inside] = grown[ex[inside], ey[inside]]
    return out


def cut_to_goals(feats: np.ndarray, pmask: np.ndarray, points: np.ndarray, radius_m: float, point_mask=None):
    """A scene model's element features (B, S, P, H + 4) (poses last: x, y first) and mask (B, P) cut to each
    row's elements near its ``points`` (B, N, 2) (real ones: ``point_mask`` (B, N), default all), padded to the
    longest row, at least one column (no call has zero keys). Unchanged when ``radius_m`` is 0
    (attention over every element)."""
    if radius_m <= 0:
        return feats, pmask
    b = len(feats)
    keeps = []
    for r in range(b):
        pts = points[r] if point_mask is None else points[r][point_mask[r]]
        keeps.append(np.flatnonzero(near_elements(pts, feats[r, 0, :, -4:-2], radius_m) & pmask[r]))
    if b == 1 and len(keeps[0]) == pmask.shape[1]:
        return feats, pmask
    width = max(1, max(len(k) for k in keeps))  # a row with nothing near keeps one padding key: the sentinel answers
    out = np.zeros((b, feats.shape[1], width, feats.shape[3]), dtype=feats.dtype)
    mask = np.zeros((b, width), dtype=bool)
    for r, k in enumerate(keeps):
        out[r, :, : len(k)] = feats[r, :, k].transpose(1, 0, 2)
        mask[r, : len(k)] = True
    return out, mask
