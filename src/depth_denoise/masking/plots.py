"""Figures of masked frames."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from depth_denoise.frames.store import Frame


def overlay(frame: Frame) -> np.ndarray:
    """(H,W,3) uint8: the LQ RGB image with the mask tinted green."""
    tinted = frame.lq_rgb.astype(np.float32)
    tinted[frame.mask] = 0.5 * tinted[frame.mask] + [0, 127, 0]
    return tinted.astype(np.uint8)


def mask_figure(frame: Frame, frame_id: str) -> Figure:
    """LQ RGB with the mask overlaid, and the LQ and aligned HQ depth (mm) inside the mask."""
    figure = Figure(figsize=(12, 3.6))
    axes = figure.subplots(1, 3)
    axes[0].imshow(overlay(frame))
    axes[0].set_title(f"{frame_id}: mask ({frame.mask.sum()} px)")
    inside = np.concatenate([frame.lq_depth[frame.mask], frame.hq_depth[frame.mask]])
    low, high = (np.nanpercentile(inside, [2, 98]) if np.isfinite(inside).any() else (0.0, 1.0))
    for ax, key, title in ((axes[1], "lq_depth", "LQ depth"), (axes[2], "hq_depth", "aligned HQ depth")):
        shown = ax.imshow(np.where(frame.mask, getattr(frame, key), np.nan), cmap="viridis", vmin=low, vmax=high)
        ax.set_title(f"{title} in the mask (mm)")
        figure.colorbar(shown, ax=ax, fraction=0.04)
    for ax in axes:
        ax.set_axis_off()
    figure.tight_layout()
    return figure
