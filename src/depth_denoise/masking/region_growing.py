"""Normal-based region growing as connected components of a k-nearest-neighbour graph."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def region_growing(points: np.ndarray, normals: np.ndarray, neighbours: int, angle_deg: float,
                   min_cluster: int, max_distance: float = np.inf) -> np.ndarray:
    """Cluster points (N,3) into smooth surfaces: two of each other's `neighbours` nearest points
    (closer than `max_distance`) are joined when their unit normals (N,3) differ by less than
    `angle_deg` (orientation ignored); clusters are the graph's connected components, built once
    and with no loop over points. Returns labels (N,) int, -1 for clusters under `min_cluster`."""
    count = points.shape[0]
    if count == 0:
        return np.zeros(0, dtype=int)
    k = min(neighbours + 1, count)
    distance, index = cKDTree(points).query(points, k=k, distance_upper_bound=max_distance)
    source = np.repeat(np.arange(count), k)
    target = index.reshape(-1)
    joined = target < count  # missing neighbours come back as index == count
    source, target = source[joined], target[joined]
    cosine = np.abs(np.einsum("ij,ij->i", normals[source], normals[target]))
    smooth = cosine >= np.cos(np.radians(angle_deg))
    graph = coo_matrix((np.ones(smooth.sum(), dtype=np.int8), (source[smooth], target[smooth])), shape=(count, count))
    _, labels = connected_components(graph, directed=False)
    sizes = np.bincount(labels)
    kept = sizes[labels] >= min_cluster
    _, relabelled = np.unique(labels[kept], return_inverse=True)
    result = np.full(count, -1)
    result[kept] = relabelled
    return result
