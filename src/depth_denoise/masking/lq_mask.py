"""The object mask from the LQ frame alone: what a robot with only a D435 can compute.

A frame wider than `width_px` is first area-downscaled to that width (the parameters below, in
pixels and voxel counts, are tuned there) and the mask brought back to its size. Then:

1. The support plane by the seeded RANSAC of `mask.support_plane`, on every `plane_stride`-th
   point of the LQ cloud (a plane needs far fewer than a full-size frame's 2 M).
2. The points between `min_height_m` and `max_height_m` above it, on a voxel grid.
3. DBSCAN keeps the largest cluster and those within `keep_within_m` of kept ones, as for the HQ
   mask; the D435's flying pixels and stray depth fall out as small clusters.
4. Back in the image: a closing of `closing_px` joins what the LQ depth left apart, and holes
   enclosed by the objects (pixels without LQ depth) are filled, since the objects' true mask
   covers them.
5. RGB: near the border, a pixel joins or leaves the mask by whether its color is nearer the
   objects' colors or the support's (the table's texture against the objects' own colors).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from depth_denoise.geometry import Camera, rescale, unproject, valid_depth
from depth_denoise.masking.dbscan import dbscan
from depth_denoise.masking.mask import fill_holes, keep_near_largest, support_plane, voxelize
from depth_denoise.params import Section, number


@dataclass(frozen=True)
class LqMaskParams(Section):
    """`dataset.lq_mask` (lengths in metres, counts in voxels, each commented in the YAML)."""

    SECTION = "dataset.lq_mask"

    width_px: int | None = number(minimum=1)  # the mask is computed at most this wide (None: at the frame's size)
    voxel_m: float = number(above=0)
    plane_distance_m: float = number(above=0)
    plane_iterations: int
    plane_stride: int  # every n-th LQ point enters the support plane's RANSAC
    min_height_m: float
    max_height_m: float
    dbscan_eps_m: float = number(above=0)
    dbscan_min_points: int
    keep_within_m: float
    min_cluster_points: int
    closing_px: int
    border_px: int
    color_margin: float
    seed: int



def lq_object_mask(lq_rgb: np.ndarray, lq_depth: np.ndarray, camera: Camera, params: LqMaskParams) -> np.ndarray:
    """(H,W) bool: the objects in an LQ frame (RGB (H,W,3) uint8, depth (H,W) mm, NaN missing),
    computed at most `params.width_px` wide."""
    if params.width_px is None or camera.width <= params.width_px:
        return _object_mask(lq_rgb, lq_depth, camera, params)
    scale = params.width_px / camera.width
    small = _object_mask(rescale(lq_rgb, scale), rescale(lq_depth, scale), camera.scaled(scale), params)
    return cv2.resize(small.astype(np.float32), (camera.width, camera.height), interpolation=cv2.INTER_LINEAR) >= 0.5


def _object_mask(lq_rgb: np.ndarray, lq_depth: np.ndarray, camera: Camera, params: LqMaskParams) -> np.ndarray:
    """`lq_object_mask` at the frame's own size."""
    empty = np.zeros(camera.shape, dtype=bool)
    valid = valid_depth(lq_depth)
    points, _ = unproject(lq_depth, camera)
    if len(points) < 3 or (plane := support_plane(points[:: max(1, params.plane_stride)], params)) is None:
        return empty
    height = points @ plane[:3] + plane[3]
    above = (height > params.min_height_m) & (height < params.max_height_m)
    if not above.any():
        return empty
    centroids, voxel_of = voxelize(points[above], params.voxel_m)
    labels = dbscan(centroids, params.dbscan_eps_m, params.dbscan_min_points)
    kept = keep_near_largest(centroids, labels, params.min_cluster_points, params.keep_within_m)
    objects = np.zeros(len(points), dtype=bool)
    objects[np.flatnonzero(above)] = kept[voxel_of]
    mask = empty.copy()
    mask[valid] = objects
    if not mask.any():
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * params.closing_px + 1,) * 2)
    mask = fill_holes(cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, kernel) > 0)
    support = empty.copy()
    support[valid] = np.abs(height) < params.plane_distance_m
    return _refine_by_color(mask, support & ~mask, lq_rgb, params)


def _refine_by_color(mask: np.ndarray, support: np.ndarray, rgb: np.ndarray, params: LqMaskParams) -> np.ndarray:
    """The mask with its `border_px` band decided by color: a band pixel is an object's when its
    color is nearer (by `color_margin`, in the mean squared 0-255 distance) the mean color of the
    mask's inside than that of the support points beside it."""
    if not support.any() or params.border_px <= 0:
        return mask
    kernel = np.ones((2 * params.border_px + 1,) * 2, np.uint8)
    inside = cv2.erode(mask.astype(np.uint8), kernel) > 0
    band = (cv2.dilate(mask.astype(np.uint8), kernel) > 0) & ~inside
    near_support = support & band
    if not inside.any() or not near_support.any():
        return mask
    object_color = rgb[inside].astype(np.float32).mean(axis=0)
    support_color = rgb[near_support].astype(np.float32).mean(axis=0)
    colors = rgb[band].astype(np.float32)  # only the band is decided
    to_object = np.square(colors - object_color).mean(axis=-1)
    to_support = np.square(colors - support_color).mean(axis=-1)
    decided = np.abs(to_object - to_support) > params.color_margin
    refined = mask.copy()
    rows, cols = np.nonzero(band)
    refined[rows[decided], cols[decided]] = (to_object < to_support)[decided]
    return fill_holes(refined)
