"""Figures of masked frames."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from depth_denoise.figures import color_limits, overlay
from depth_denoise.frames.store import Frame


def mask_figure(frame: Frame, frame_id: str) -> Figure:
    """LQ RGB with the mask overlaid, and the LQ and aligned HQ depth (mm) inside the mask."""
    figure = Figure(figsize=(12, 3.6))
    axes = figure.subplots(1, 3)
    axes[0].imshow(overlay(frame.lq_rgb, frame.mask))
    axes[0].set_title(f"{frame_id}: mask ({frame.mask.sum()} px)")
    low, high = color_limits([frame.lq_depth[frame.mask], frame.hq_depth[frame.mask]])
    for ax, key, title in ((axes[1], "lq_depth", "LQ depth"), (axes[2], "hq_depth", "aligned HQ depth")):
        shown = ax.imshow(np.where(frame.mask, getattr(frame, key), np.nan), cmap="viridis", vmin=low, vmax=high)
        ax.set_title(f"{title} in the mask (mm)")
        figure.colorbar(shown, ax=ax, fraction=0.04)
    for ax in axes:
        ax.set_axis_off()
    figure.tight_layout()
    return figure
