"""DBSCAN with Open3D's labels (`PointCloud.cluster_dbscan`), faster: the deployed chain runs it
on every frame.

Neighbours are found on a grid of `eps` cells (each point against the 27 cells around its own),
then clusters grow from core points in index order, as Open3D's scan makes them: cluster k is
the one whose first core point comes k-th, and a border point (within `eps` of a core point,
fewer than `min_points` neighbours itself) joins the first cluster that reaches it. The labels
are Open3D's own, so the masks do not move (tested against it).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from depth_denoise.masking.grid import cell_keys


def dbscan(points: np.ndarray, eps: float, min_points: int) -> np.ndarray:
    """Labels (N,) int64 of points (N,3) m: clusters numbered from 0, -1 for noise; a point is a
    core point with at least `min_points` points (itself included) closer than `eps`."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    points = np.asarray(points, dtype=np.float64)
    keys, span = cell_keys(points, eps, margin=1)  # a margin of one cell: the 27 around any cell have keys
    order = np.argsort(keys, kind="stable")
    cells, counts = np.unique(keys[order], return_counts=True)
    cell_starts = np.concatenate([[0], np.cumsum(counts)])
    starts, neighbours = _neighbours(np.ascontiguousarray(points[order]), float(eps), cells, cell_starts, span)
    position = np.empty(len(order), dtype=np.int64)
    position[order] = np.arange(len(order))
    return _clusters(starts, neighbours, position, min_points)


@njit(cache=True, nogil=True)
def _neighbours(points: np.ndarray, eps: float, cell_keys: np.ndarray, cell_starts: np.ndarray,
                span: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each point's neighbours closer than `eps` (itself included) as CSR (starts (N+1,),
    neighbours), for points (N,3) sorted by cell: cell c holds `cell_starts[c]:cell_starts[c+1]`
    and has key `cell_keys[c]` (sorted) on a grid of `span` (3,) cells."""
    cells = len(cell_keys)
    around = np.full((cells, 27), -1, np.int64)  # the occupied cells around each cell
    capacity = 0
    for c in range(cells):
        found = 0
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                for dz in range(-1, 2):
                    key = cell_keys[c] + (dx * span[1] + dy) * span[2] + dz
                    d = np.searchsorted(cell_keys, key)
                    if d < cells and cell_keys[d] == key:
                        around[c, found] = d
                        found += 1
                        capacity += (cell_starts[c + 1] - cell_starts[c]) * (cell_starts[d + 1] - cell_starts[d])
    starts = np.zeros(len(points) + 1, np.int64)
    neighbours = np.empty(capacity + 1, np.int64)
    eps2, at = eps * eps, 0
    for c in range(cells):
        for i in range(cell_starts[c], cell_starts[c + 1]):
            x, y, z = points[i, 0], points[i, 1], points[i, 2]
            for d in around[c]:
                if d < 0:
                    break
                for j in range(cell_starts[d], cell_starts[d + 1]):
                    ex, ey, ez = points[j, 0] - x, points[j, 1] - y, points[j, 2] - z
                    neighbours[at] = j  # kept by advancing past it: no branch (a third are neighbours)
                    at += ex * ex + ey * ey + ez * ez < eps2
            starts[i + 1] = at
    return starts, neighbours


@njit(cache=True, nogil=True)
def _clusters(starts: np.ndarray, neighbours: np.ndarray, position: np.ndarray, min_points: int) -> np.ndarray:
    """Labels (N,) in the points' own order, by Open3D's scan over them (point i is at
    `position[i]` of the neighbour lists)."""
    labels = np.full(len(position), -2, np.int64)  # by position; -2: not yet seen
    stack = np.empty(len(position), np.int64)  # each point is pushed once, when it is labelled
    label = 0
    for i in range(len(position)):
        first = position[i]
        if labels[first] != -2:
            continue
        if starts[first + 1] - starts[first] < min_points:
            labels[first] = -1  # noise, unless a cluster reaches it later
            continue
        labels[first], stack[0], top = label, first, 1
        while top:
            top -= 1
            p = stack[top]
            for q in neighbours[starts[p]:starts[p + 1]]:
                if labels[q] == -2 and starts[q + 1] - starts[q] >= min_points:
                    stack[top] = q
                    top += 1
                if labels[q] < 0:
                    labels[q] = label
        label += 1
    return labels[position]
