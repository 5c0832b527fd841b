"""What every figure shares: the mask overlay and the color limits of depth images."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np


def overlay(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(H,W,3) uint8: the RGB image (H,W,3) uint8 with the (H,W) bool mask tinted green."""
    tinted = rgb.astype(np.float32)
    tinted[mask] = 0.5 * tinted[mask] + [0, 127, 0]
    return tinted.astype(np.uint8)


def color_limits(images: Iterable[np.ndarray], percentiles: tuple[float, float] = (2, 98)) -> tuple[float, float]:
    """(low, high): the `percentiles` of the finite values of all `images` (mm), (0, 1) when none
    is finite, so one color scale serves every panel of a figure."""
    values = np.concatenate([np.ravel(image)[np.isfinite(np.ravel(image))] for image in images])
    return tuple(float(x) for x in np.percentile(values, percentiles)) if values.size else (0.0, 1.0)
