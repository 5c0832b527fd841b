"""Figures of masked frames."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from depth_denoise.frames.store import Frame


def mask_figure(frame: Frame, frame_id: str) -> Figure:
    """LQ RGB with the mask overlaid, and the LQ and aligned HQ depth (mm) inside the mask."""
    figure = Figure(figsize=(12, 3.6))
    axes = figure.subplots(1, 3)
    overlay = frame.lq_rgb.astype(np.float32)
    overlay[frame.mask] = 0.5 * overlay[frame.mask] + [0, 127, 0]
    axes[0].imshow(overlay.astype(np.uint8))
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


def pair_figure(source: Frame, augmented: Frame, source_id: str, augmented_id: str) -> Figure:
    """A source frame above its augmentation: LQ RGB with the mask, LQ depth, aligned HQ depth."""
    figure = Figure(figsize=(12, 6.4))
    axes = figure.subplots(2, 3)
    depths = np.concatenate([f.hq_depth[f.mask] for f in (source, augmented)])
    low, high = np.nanpercentile(depths, [2, 98]) if np.isfinite(depths).any() else (0.0, 1.0)
    for row, frame, name in ((axes[0], source, source_id), (axes[1], augmented, augmented_id)):
        overlay = frame.lq_rgb.astype(np.float32)
        overlay[frame.mask] = 0.5 * overlay[frame.mask] + [0, 127, 0]
        row[0].imshow(overlay.astype(np.uint8))
        row[0].set_title(f"{name}: LQ RGB and mask")
        for ax, key in ((row[1], "lq_depth"), (row[2], "hq_depth")):
            ax.imshow(getattr(frame, key), cmap="viridis", vmin=low, vmax=high)
            ax.set_title(f"{name}: {key} (mm)")
    for ax in axes.ravel():
        ax.set_axis_off()
    figure.tight_layout()
    return figure
