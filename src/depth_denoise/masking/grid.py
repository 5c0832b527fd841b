"""Points on a grid of cubic cells: the voxels of the masks' clustering, DBSCAN's neighbour cells."""

from __future__ import annotations

import numpy as np


def cell_keys(points: np.ndarray, size: float, margin: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Each point's (N,3) m cell on a grid of `size` m cells as one int64 (N,) (row-major, so
    sorting by it sorts by cell), on the occupied cells' box grown by `margin` cells on each side;
    and that box's shape (3,) in cells."""
    cells = np.floor(points / size).astype(np.int64)
    cells -= cells.min(axis=0) - margin
    shape = cells.max(axis=0) + 1 + margin
    return np.ravel_multi_index(cells.T, shape), shape
