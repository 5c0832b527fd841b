"""Resizing images the way the network sees them: area averages, depth over its valid pixels."""

from __future__ import annotations

import cv2
import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.geometry.projection import zero_filled


def check_image_scale(scale: float, parameter: str = "train.image_scale") -> float:
    """`scale` itself when it lies in (0, 1]; raises naming `parameter` otherwise."""
    if isinstance(scale, bool) or not isinstance(scale, int | float) or not 0 < scale <= 1:
        raise InputError(f"parameter {parameter} must be in (0, 1], got {scale!r}")
    return scale


def rescale(image: np.ndarray, scale: float) -> np.ndarray:
    """An (H,W) or (H,W,C) image resized by `scale` (`resize` to the rounded size)."""
    height, width = image.shape[:2]
    return resize(image, (max(1, round(height * scale)), max(1, round(width * scale))))


def resize(image: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """An (H,W) or (H,W,C) image resized to `shape` (height, width), every output pixel the area
    of input pixels it covers (centred, like the bilinear upsampling of `Denoiser`): color
    area-averaged, depth (float, NaN missing) averaged over its valid pixels (missing where fewer
    than half are), a bool mask true where at least half of the area is. The image itself when
    it has that shape."""
    if image.shape[:2] == tuple(shape):
        return image
    size = (shape[1], shape[0])

    def area(values: np.ndarray) -> np.ndarray:
        return cv2.resize(values, size, interpolation=cv2.INTER_AREA)

    if image.dtype == bool:
        return area(image.astype(np.float32)) >= 0.5
    if np.issubdtype(image.dtype, np.floating):
        valid = np.isfinite(image)
        coverage = area(valid.astype(np.float32))
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = area(zero_filled(image, valid)) / coverage
        return np.where(coverage >= 0.5, mean, np.nan).astype(image.dtype)
    return area(image)
