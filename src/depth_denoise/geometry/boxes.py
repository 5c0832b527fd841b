"""Boxes of pixels in an image."""

from __future__ import annotations

import numpy as np


def objects_box(mask: np.ndarray, margin: int) -> tuple[int, int, int, int]:
    """(u0, v0, width, height): the (H,W) bool mask's bounding box grown by `margin` pixels,
    clipped to the image."""
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    top, left = max(rows[0] - margin, 0), max(cols[0] - margin, 0)
    bottom, right = min(rows[-1] + 1 + margin, mask.shape[0]), min(cols[-1] + 1 + margin, mask.shape[1])
    return int(left), int(top), int(right - left), int(bottom - top)


def box_mask(mask: np.ndarray) -> np.ndarray:
    """(H,W) bool: True on the bounding box of the (H,W) bool `mask` (none where it is empty)."""
    box = np.zeros_like(mask, dtype=bool)
    if mask.any():
        left, top, width, height = objects_box(mask, 0)
        box[top:top + height, left:left + width] = True
    return box
