"""Figures of augmented frames."""

from __future__ import annotations

from matplotlib.figure import Figure

from depth_denoise.figures import color_limits, overlay
from depth_denoise.frames.store import Frame


def pair_figure(source: Frame, augmented: Frame, source_id: str, augmented_id: str) -> Figure:
    """A source frame above its augmentation: LQ RGB with the mask, LQ depth, aligned HQ depth."""
    figure = Figure(figsize=(12, 6.4))
    axes = figure.subplots(2, 3)
    low, high = color_limits(frame.hq_depth[frame.mask] for frame in (source, augmented))
    for row, frame, name in ((axes[0], source, source_id), (axes[1], augmented, augmented_id)):
        row[0].imshow(overlay(frame.lq_rgb, frame.mask))
        row[0].set_title(f"{name}: LQ RGB and mask")
        for ax, key in ((row[1], "lq_depth"), (row[2], "hq_depth")):
            ax.imshow(getattr(frame, key), cmap="viridis", vmin=low, vmax=high)
            ax.set_title(f"{name}: {key} (mm)")
    for ax in axes.ravel():
        ax.set_axis_off()
    figure.tight_layout()
    return figure
