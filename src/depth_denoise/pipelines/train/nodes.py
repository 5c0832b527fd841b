"""Nodes of the train pipeline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from depth_denoise.frames import FrameStore
from depth_denoise.model.params import TrainParams
from depth_denoise.model.plots import loss_figure
from depth_denoise.model.training import train
from depth_denoise.tracking import active_run


def train_model(augmented_frames: FrameStore, masked_frames: FrameStore, split: dict[str, list[str]],
                models_dir: Path, train_params: dict[str, Any]) -> tuple[dict[str, Any], Figure]:
    """Train the UNet (Lightning writes the checkpoints to data/06_models, and its losses to the
    run's MLflow run where it is tracked); a summary of the run and the loss curve."""
    training = train(augmented_frames, masked_frames, split, TrainParams.from_params(train_params), models_dir,
                     active_run())
    return training.summary, loss_figure(training.metrics_csv)
