"""Depth edges of an aligned frame, and the pixels whose aligned HQ depth can be trusted."""

from __future__ import annotations

import cv2
import numpy as np

DEPTH_EDGE_MM = 10.0  # a 3x3 neighbourhood of the aligned HQ depth spanning more than this holds an edge
_SQUARE = np.ones((3, 3), np.uint8)


def depth_steps(depth: np.ndarray, step_mm: float = DEPTH_EDGE_MM) -> np.ndarray:
    """(H,W) bool: pixels whose 3x3 neighbourhood of valid `depth` (H,W) mm (NaN missing) spans
    more than `step_mm`."""
    valid = np.isfinite(depth)
    far = np.float32(1e7)  # mm: beyond any depth, so a neighbourhood without depth spans less than nothing
    high = cv2.dilate(np.where(valid, depth, -far).astype(np.float32), _SQUARE)
    low = cv2.erode(np.where(valid, depth, far).astype(np.float32), _SQUARE)
    return (high - low) > step_mm


def trusted_region(hq_mask: np.ndarray, hq_depth: np.ndarray, step_mm: float = DEPTH_EDGE_MM) -> np.ndarray:
    """(H,W) bool: the pixels of `hq_mask` (the HQ-derived mask before its LQ refinement, edges
    included) where the aligned `hq_depth` (H,W) mm is valid and none of its 3x3 neighbours
    differs by more than `step_mm`: a pixel beside a depth step may take either surface's depth,
    as the step runs between the HQ's samples and the extrinsic places it a fraction of a pixel
    off."""
    return hq_mask & np.isfinite(hq_depth) & ~depth_steps(hq_depth, step_mm)
