"""The network's input, the same for training and for inference on a robot."""

from __future__ import annotations

import cv2
import numpy as np

from depth_denoise.geometry import valid_depth

#: the network input's channels (`network_input`): RGB 0-2, LQ depth, mask, optionally valid depth
DEPTH_CHANNEL, MASK_CHANNEL, VALID_CHANNEL = 3, 4, 5


def input_channels(valid_channel: bool) -> int:
    """How many channels `network_input` stacks: 5, or 6 with the valid-depth channel."""
    return VALID_CHANNEL + 1 if valid_channel else VALID_CHANNEL


def network_input(lq_rgb: np.ndarray, lq_depth: np.ndarray, mask: np.ndarray, depth_scale_mm: float,
                  valid_channel: bool) -> np.ndarray:
    """(C,H,W) float32: RGB in [0, 1], LQ depth / depth_scale_mm, the mask, and optionally the
    valid-depth mask (C = 5 or 6). Pixels outside the mask, and missing depth, are blanked to 0
    (the paper blanks what is not an object)."""
    inside = mask.astype(np.float32)
    valid = valid_depth(lq_depth)
    channels = [lq_rgb[..., k].astype(np.float32) / 255.0 * inside for k in range(3)]
    channels.append(np.where(valid, lq_depth, 0.0).astype(np.float32) / np.float32(depth_scale_mm) * inside)
    channels.append(inside)
    if valid_channel:
        channels.append((valid & mask).astype(np.float32))
    return np.stack(channels)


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
