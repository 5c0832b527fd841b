"""Figures of training."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure


def loss_figure(metrics_csv: Path) -> Figure:
    """Training and validation loss per epoch from Lightning's CSV log."""
    metrics = pd.read_csv(metrics_csv)
    figure = Figure(figsize=(7, 4))
    axes = figure.subplots()
    for column, label in (("train/loss_epoch", "train"), ("val/loss", "validation")):
        if column in metrics:
            series = metrics[["epoch", column]].dropna()
            axes.plot(series["epoch"], series[column], marker="o", label=label)
    axes.set(xlabel="epoch", ylabel="masked loss (mm)", title="training")
    axes.legend()
    figure.tight_layout()
    return figure
