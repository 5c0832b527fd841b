"""Resizing images the way the network sees them: area averages, depth over its valid pixels."""

from __future__ import annotations

import cv2
import numpy as np


def rescale(image: np.ndarray, scale: float) -> np.ndarray:
    """An (H,W) or (H,W,C) image resized by `scale`, every output pixel the area of input pixels
    it covers (centred, like the bilinear upsampling of `Denoiser`): color area-averaged, depth
    (float, NaN missing) averaged over its valid pixels (missing where fewer than half are), a
    bool mask true where at least half of the area is."""
    if scale == 1.0:
        return image
    height, width = image.shape[:2]
    size = (max(1, round(width * scale)), max(1, round(height * scale)))

    def area(values: np.ndarray) -> np.ndarray:
        return cv2.resize(values, size, interpolation=cv2.INTER_AREA)

    if image.dtype == bool:
        return area(image.astype(np.float32)) >= 0.5
    if np.issubdtype(image.dtype, np.floating):
        valid = np.isfinite(image)
        coverage = area(valid.astype(np.float32))
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = area(np.where(valid, image, 0).astype(np.float32)) / coverage
        return np.where(coverage >= 0.5, mean, np.nan).astype(image.dtype)
    return area(image)
