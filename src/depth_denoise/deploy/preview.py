"""A side-by-side preview of one denoised LQ frame."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from depth_denoise.figures import color_limits, overlay


def preview_figure(rgb: np.ndarray, lq_depth: np.ndarray, denoised: np.ndarray, mask: np.ndarray,
                   frame_id: str) -> Figure:
    """LQ RGB with the network's mask, the LQ depth, the denoised depth (one color scale, mm) and
    their difference."""
    figure = Figure(figsize=(16, 4.2), layout="constrained")
    axes = figure.subplots(1, 4)
    axes[0].imshow(overlay(rgb, mask))
    axes[0].set_title(f"{frame_id}: LQ RGB and mask")
    low, high = color_limits([lq_depth[mask], denoised[mask]])
    for ax, image, title in ((axes[1], lq_depth, "LQ depth (mm)"), (axes[2], denoised, "denoised (mm)")):
        shown = ax.imshow(image, cmap="viridis", vmin=low, vmax=high)
        ax.set_title(title)
    figure.colorbar(shown, ax=list(axes[1:3]), fraction=0.02)
    change = axes[3].imshow(denoised - lq_depth, cmap="coolwarm", vmin=-20, vmax=20)
    axes[3].set_title("denoised − LQ (mm)")
    figure.colorbar(change, ax=axes[3], fraction=0.04)
    for ax in axes:
        ax.set_axis_off()
    return figure
