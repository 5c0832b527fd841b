"""Figures of the evaluation: the paper's box plots, a sample like its Fig. 1, error maps."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from depth_denoise.evaluation.metrics import METRICS
from depth_denoise.figures import color_limits
from depth_denoise.frames import Frame
from depth_denoise.geometry import objects_box

UNITS = {"mse": "mm²"}


def box_figure(table: pd.DataFrame, reference: str) -> Figure:
    """One box plot per metric over the frames: each method against `reference`, side by side."""
    rows = table[table["reference"] == reference]
    methods = list(rows["method"].unique())
    figure = Figure(figsize=(4 + 1.2 * len(methods) * 3, 7.5))
    for ax, metric in zip(figure.subplots(2, 3).ravel(), METRICS, strict=True):
        values = [rows.loc[rows["method"] == m, metric].dropna().to_numpy() for m in methods]
        ax.boxplot(values, tick_labels=[f"{m}/{reference}" for m in methods], showmeans=True)
        ax.set_title(metric)
        ax.set_ylabel(UNITS.get(metric, "mm"))
        ax.tick_params(axis="x", labelrotation=30)
    figure.suptitle(f"test frames against the {reference.replace('_', ' ')} (triangle: mean)")
    figure.tight_layout()
    return figure


def _crop(frame: Frame, margin_px: int) -> tuple[slice, slice]:
    u0, v0, width, height = objects_box(frame.mask, margin_px)
    return slice(v0, v0 + height), slice(u0, u0 + width)


def sample_figure(frame: Frame, prediction: np.ndarray, frame_id: str, margin_px: int) -> Figure:
    """LQ RGB, LQ depth, aligned HQ depth and the prediction, cropped to the objects, the depths
    inside the mask on one color scale (mm)."""
    rows, cols = _crop(frame, margin_px)
    panels = {title: np.where(frame.mask, depth, np.nan)[rows, cols] for title, depth in (
        ("LQ depth (input)", frame.lq_depth), ("HQ depth (target)", frame.hq_depth), ("prediction", prediction))}
    low, high = color_limits(panels.values())
    figure = Figure(figsize=(16, 4.2), layout="constrained")
    axes = figure.subplots(1, 4)
    axes[0].imshow(frame.lq_rgb[rows, cols])
    axes[0].set_title(f"{frame_id}: LQ RGB")
    for ax, (title, depth) in zip(axes[1:], panels.items(), strict=True):
        shown = ax.imshow(depth, cmap="viridis", vmin=low, vmax=high)
        ax.set_title(title)
    figure.colorbar(shown, ax=list(axes), fraction=0.02, label="depth (mm)")
    for ax in axes:
        ax.set_axis_off()
    return figure


def error_figure(frame: Frame, estimates: dict[str, np.ndarray], frame_id: str, margin_px: int) -> Figure:
    """|estimate − HQ depth| (mm) of the input and each estimate, cropped to the objects, inside
    the mask, on one color scale."""
    rows, cols = _crop(frame, margin_px)
    errors = {name: np.abs(np.where(frame.mask, depth, np.nan) - frame.hq_depth)[rows, cols]
              for name, depth in ({"input": frame.lq_depth} | estimates).items()}
    _, high = color_limits(errors.values(), (0, 98))
    figure = Figure(figsize=(4 * len(errors), 4), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(errors)))
    for ax, (name, error) in zip(axes, errors.items(), strict=True):
        shown = ax.imshow(error, cmap="magma", vmin=0.0, vmax=high)
        ax.set_title(f"{frame_id}: |{name} − HQ depth|")
        ax.set_axis_off()
    figure.colorbar(shown, ax=list(axes), fraction=0.02, label="error (mm)")
    return figure

