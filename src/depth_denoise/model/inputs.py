"""The network's input, the same for training and for inference on a robot."""

from __future__ import annotations

import numpy as np

from depth_denoise.geometry import valid_depth, zero_filled

#: the network input's channels (`network_input`): RGB 0-2, LQ depth, then the mask (unless the
#: model has none) and optionally the valid-depth mask
DEPTH_CHANNEL, MASK_CHANNEL = 3, 4


def input_channels(valid_channel: bool, mask_channel: bool = True) -> int:
    """How many channels `network_input` stacks: 4, one more with the mask, one more with the
    valid-depth channel."""
    return DEPTH_CHANNEL + 1 + mask_channel + valid_channel


def network_input(lq_rgb: np.ndarray, lq_depth: np.ndarray, mask: np.ndarray | None, depth_scale_mm: float,
                  valid_channel: bool) -> np.ndarray:
    """(C,H,W) float32: RGB in [0, 1], LQ depth / depth_scale_mm, the mask (none when `mask` is
    None: the whole frame is the network's), and optionally the valid-depth mask. Pixels outside
    the mask, and missing depth, are blanked to 0 (the paper blanks what is not an object)."""
    inside = np.ones(lq_depth.shape, np.float32) if mask is None else mask.astype(np.float32)
    valid = valid_depth(lq_depth)
    channels = [lq_rgb[..., k].astype(np.float32) / 255.0 * inside for k in range(3)]
    channels.append(zero_filled(lq_depth, valid) / np.float32(depth_scale_mm) * inside)
    if mask is not None:
        channels.append(inside)
    if valid_channel:
        channels.append((valid & (inside > 0)).astype(np.float32))
    return np.stack(channels)
