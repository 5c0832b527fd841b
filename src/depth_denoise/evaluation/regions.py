"""Where the error sits: the edge band of a frame's evaluated pixels, and its interior."""

from __future__ import annotations

import cv2
import numpy as np

from depth_denoise.geometry.edges import DEPTH_EDGE_MM, depth_steps

EDGE_BAND_PX = 2  # pixels this close to an edge are the edge band


def edge_band(hq_depth: np.ndarray, mask: np.ndarray, width_px: int = EDGE_BAND_PX,
              step_mm: float = DEPTH_EDGE_MM) -> np.ndarray:
    """(H,W) bool: pixels within `width_px` of a depth edge of `hq_depth` (H,W) mm (a 3x3
    neighbourhood spanning more than `step_mm`, or holding pixels with and without depth) or of
    the border of `mask` (H,W) bool."""
    valid = np.isfinite(hq_depth)
    square = np.ones((3, 3), np.uint8)
    edges = [depth_steps(hq_depth, step_mm), valid.astype(np.uint8), mask.astype(np.uint8)]
    edges[1:] = [cv2.dilate(binary, square).astype(bool) & ~cv2.erode(binary, square).astype(bool)
                 for binary in edges[1:]]
    band = np.ones((2 * width_px - 1,) * 2, np.uint8)  # the 3x3 test marks a pixel each side already
    return cv2.dilate(np.logical_or.reduce(edges).astype(np.uint8), band).astype(bool)
