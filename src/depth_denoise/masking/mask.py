"""The object mask of an aligned frame (paper §Masking), without hand-picked points.

1. The aligned HQ cloud (in the LQ camera frame) is cropped to the space above the support
   plane, found by a seeded RANSAC, and inside an optional box.
2. Normals (Open3D) and normal-based region growing split it into smooth surfaces.
3. Surfaces lying on the plane, or near configured background points, are rejected (fragments
   too small to form a surface, on sharply curved parts, only when they lie on the plane).
4. DBSCAN (`masking.dbscan`, with Open3D's labels) keeps the largest cluster and those within
   `keep_within_m` of kept ones; small clusters are outliers.
5. The kept HQ points give the HQ mask (enclosed holes filled); DBSCAN on the LQ cloud inside it
   gives the LQ mask: every pixel the LQ depth does not contradict (kept LQ points, and pixels
   without LQ depth, which the network is to fill); the mask is their intersection.

Clustering runs on a voxel grid (`voxel_m`) and labels go back to every point, so point counts
are physical (voxels of surface), not pixels: the thresholds hold at any resolution.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import open3d as o3d
from numba import njit
from scipy.spatial import cKDTree

from depth_denoise.errors import InputError
from depth_denoise.frames.store import Frame
from depth_denoise.geometry import Camera, unproject, valid_depth
from depth_denoise.masking.dbscan import dbscan
from depth_denoise.masking.grid import cell_keys
from depth_denoise.masking.region_growing import region_growing
from depth_denoise.params import Section, number


@dataclass(frozen=True)
class MaskParams(Section):
    """`dataset.mask` parameters (lengths in metres, counts in voxels)."""

    SECTION = "dataset.mask"

    voxel_m: float = number(above=0)
    plane_distance_m: float = number(above=0)
    plane_iterations: int
    min_height_m: float
    max_height_m: float
    box_min_m: tuple[float, float, float] | None
    box_max_m: tuple[float, float, float] | None
    background_points_m: tuple[tuple[float, float, float], ...]
    background_distance_m: float
    normal_neighbours: int
    region_neighbours: int
    region_angle_deg: float = number(above=0)
    region_min_points: int
    support_distance_m: float
    dbscan_eps_m: float = number(above=0)
    dbscan_min_points: int
    keep_within_m: float
    min_cluster_points: int
    lq_dbscan_eps_m: float = number(above=0)
    lq_dbscan_min_points: int
    seed: int

    def __post_init__(self) -> None:
        if not self.min_height_m < self.max_height_m:
            raise InputError("parameters dataset.mask.min_height_m must be below dataset.mask.max_height_m")



def _cloud(points: np.ndarray) -> o3d.geometry.PointCloud:
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.ascontiguousarray(points, dtype=np.float64)))


def voxelize(points: np.ndarray, voxel: float) -> tuple[np.ndarray, np.ndarray]:
    """Centroids (M,3) of the occupied voxels and each point's voxel (N,)."""
    if not len(points):
        return np.zeros((0, 3)), np.zeros(0, dtype=np.intp)
    keys, _ = cell_keys(points, voxel)  # one int64 per voxel: a 1-D unique
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    centroids = np.stack([np.bincount(inverse, weights=points[:, k]) for k in range(3)], axis=1)
    return centroids / counts[:, None], inverse


def fill_holes(mask: np.ndarray) -> np.ndarray:
    """(H,W) bool: `mask` with every region of False it encloses (not 4-connected to the border)
    set True; scipy's `binary_fill_holes` with its default structure, by one OpenCV flood fill."""
    padded = np.pad(mask.astype(np.uint8), 1)
    cv2.floodFill(padded, None, (0, 0), 2, flags=4)
    return (padded != 2)[1:-1, 1:-1]


@njit(cache=True, nogil=True)
def _inlier_counts(points: np.ndarray, normals: np.ndarray, offsets: np.ndarray, distance: float) -> np.ndarray:
    """(K,) int: points (M,3) within `distance` of each plane (normals (K,3), offsets (K,))."""
    x, y, z = points[:, 0].copy(), points[:, 1].copy(), points[:, 2].copy()  # contiguous: the loop vectorizes
    counts = np.zeros(len(normals), dtype=np.int64)
    for k in range(len(normals)):
        a, b, c, d = normals[k, 0], normals[k, 1], normals[k, 2], offsets[k]
        inliers = 0
        for i in range(len(x)):
            inliers += abs(x[i] * a + y[i] * b + z[i] * c + d) < distance
        counts[k] = inliers
    return counts


def support_plane(points: np.ndarray, params: MaskParams) -> np.ndarray | None:
    """The largest plane (a, b, c, d), unit normal facing the camera at the origin (d > 0), or
    None when the points span no plane:
    RANSAC over the cloud on a 2·voxel_m grid with a generator seeded by `params.seed` (Open3D's
    `segment_plane` runs its trials in threads and is not reproducible), then a least-squares
    refit to the inliers."""
    sample, _ = voxelize(points, 2 * params.voxel_m)
    rng = np.random.default_rng(params.seed)
    corners = sample[rng.integers(0, len(sample), (params.plane_iterations, 3))]  # (K,3,3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    normals, corners = normals[lengths > 0] / lengths[lengths > 0, None], corners[lengths > 0]
    offsets = -np.einsum("kj,kj->k", normals, corners[:, 0])
    if not len(normals):
        return None
    best = int(np.argmax(_inlier_counts(sample, normals, offsets, params.plane_distance_m)))
    fitted = sample[np.abs(sample @ normals[best] + offsets[best]) < params.plane_distance_m]
    centre = fitted.mean(axis=0)
    normal = np.linalg.svd(fitted - centre, full_matrices=False)[2][2]
    plane = np.append(normal, -normal @ centre)
    return plane if plane[3] > 0 else -plane


def keep_near_largest(points: np.ndarray, labels: np.ndarray, min_points: int, within: float) -> np.ndarray:
    """Bool (N,): points of the largest cluster, and of clusters of at least `min_points` within
    `within` of a kept one (grown until nothing more joins). Label -1 is noise."""
    sizes = np.bincount(labels[labels >= 0]) if (labels >= 0).any() else np.zeros(0, dtype=int)
    candidates = [c for c in np.argsort(-sizes) if sizes[c] >= min_points]
    if not candidates:
        return np.zeros(labels.shape, dtype=bool)
    kept = [candidates.pop(0)]
    grown = True
    while grown and candidates:
        grown = False
        tree = cKDTree(points[np.isin(labels, kept)])
        for cluster in list(candidates):
            if np.isfinite(tree.query(points[labels == cluster], distance_upper_bound=within)[0]).any():
                kept.append(cluster)
                candidates.remove(cluster)
                grown = True
    return np.isin(labels, kept)


def hq_object_points(points: np.ndarray, params: MaskParams) -> np.ndarray:
    """Bool (N,): the aligned HQ points (N,3) metres that belong to objects (steps 1-4)."""
    if points.shape[0] < 3:
        return np.zeros(points.shape[0], dtype=bool)
    plane = support_plane(points, params)
    if plane is None:
        return np.zeros(points.shape[0], dtype=bool)
    height = points @ plane[:3] + plane[3]
    crop = (height > params.min_height_m) & (height < params.max_height_m)
    if params.box_min_m is not None:
        crop &= (points >= params.box_min_m).all(axis=1)
    if params.box_max_m is not None:
        crop &= (points <= params.box_max_m).all(axis=1)
    chosen = np.flatnonzero(crop)
    if chosen.size < params.region_min_points:
        return np.zeros(points.shape[0], dtype=bool)
    centroids, voxel_of = voxelize(points[chosen], params.voxel_m)

    cloud = _cloud(centroids)
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(params.normal_neighbours))
    regions = region_growing(centroids, np.asarray(cloud.normals), params.region_neighbours, params.region_angle_deg,
                             params.region_min_points, max_distance=3 * params.voxel_m)
    voxel_height = centroids @ plane[:3] + plane[3]
    # fragments too small to be a region (sharply curved parts, noise) are judged voxel by voxel
    accepted = (regions >= 0) | (voxel_height >= params.support_distance_m)
    for region in np.unique(regions[regions >= 0]):
        members = regions == region
        if np.median(voxel_height[members]) < params.support_distance_m:
            accepted[members] = False  # a part of the support
    if params.background_points_m:
        near_background = cKDTree(np.array(params.background_points_m)).query(
            centroids, distance_upper_bound=params.background_distance_m)[0]
        for region in np.unique(regions[np.isfinite(near_background) & accepted]):
            accepted[regions == region] = False

    labels = np.full(len(centroids), -1)
    labels[accepted] = dbscan(centroids[accepted], params.dbscan_eps_m, params.dbscan_min_points)
    kept_voxels = keep_near_largest(centroids, labels, params.min_cluster_points, params.keep_within_m)
    objects = np.zeros(points.shape[0], dtype=bool)
    objects[chosen] = kept_voxels[voxel_of]
    return objects


def lq_object_points(points: np.ndarray, params: MaskParams) -> np.ndarray:
    """Bool (N,): LQ points (N,3) inside the HQ mask that DBSCAN keeps (flying pixels and
    stray depth dropped)."""
    if points.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    centroids, voxel_of = voxelize(points, params.voxel_m)
    labels = dbscan(centroids, params.lq_dbscan_eps_m, params.lq_dbscan_min_points)
    kept = keep_near_largest(centroids, labels, params.min_cluster_points, params.keep_within_m)
    return kept[voxel_of]


def hq_object_mask(frame: Frame, camera: Camera, params: MaskParams) -> np.ndarray:
    """(H,W) bool: the objects of an aligned frame by its HQ cloud alone (holes filled)."""
    hq_valid = valid_depth(frame.hq_depth)
    hq_points, _ = unproject(frame.hq_depth, camera)
    hq_mask = np.zeros(camera.shape, dtype=bool)
    hq_mask[hq_valid] = hq_object_points(hq_points, params)
    return fill_holes(hq_mask)


def object_mask(frame: Frame, camera: Camera, params: MaskParams, hq_mask: np.ndarray | None = None) -> np.ndarray:
    """(H,W) bool: the objects of an aligned frame, by the HQ cloud (`hq_mask`, computed when not
    given) refined with the LQ cloud; empty when the LQ frame has no depth (nothing to train on)."""
    if not valid_depth(frame.lq_depth).any():
        return np.zeros(camera.shape, dtype=bool)
    hq_mask = hq_object_mask(frame, camera, params) if hq_mask is None else hq_mask
    inside = hq_mask & valid_depth(frame.lq_depth)
    lq_depth = np.where(inside, frame.lq_depth, np.nan).astype(np.float32)
    lq_points, _ = unproject(lq_depth, camera)
    contradicted = inside.copy()
    contradicted[inside] = ~lq_object_points(lq_points, params)
    return hq_mask & ~contradicted
