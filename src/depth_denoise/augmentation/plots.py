"""Figures of augmented frames."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from depth_denoise.frames.store import Frame
from depth_denoise.masking.plots import overlay


def pair_figure(source: Frame, augmented: Frame, source_id: str, augmented_id: str) -> Figure:
    """A source frame above its augmentation: LQ RGB with the mask, LQ depth, aligned HQ depth."""
    figure = Figure(figsize=(12, 6.4))
    axes = figure.subplots(2, 3)
    depths = np.concatenate([f.hq_depth[f.mask] for f in (source, augmented)])
    low, high = np.nanpercentile(depths, [2, 98]) if np.isfinite(depths).any() else (0.0, 1.0)
    for row, frame, name in ((axes[0], source, source_id), (axes[1], augmented, augmented_id)):
        row[0].imshow(overlay(frame))
        row[0].set_title(f"{name}: LQ RGB and mask")
        for ax, key in ((row[1], "lq_depth"), (row[2], "hq_depth")):
            ax.imshow(getattr(frame, key), cmap="viridis", vmin=low, vmax=high)
            ax.set_title(f"{name}: {key} (mm)")
    for ax in axes.ravel():
        ax.set_axis_off()
    figure.tight_layout()
    return figure
