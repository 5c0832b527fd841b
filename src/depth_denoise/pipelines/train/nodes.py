"""Nodes of the train pipeline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from depth_denoise.frames import FrameStore
from depth_denoise.model.training import train


def train_model(augmented_frames: FrameStore, masked_frames: FrameStore, split: dict[str, list[str]],
                models_dir: Path, params: dict[str, Any]) -> tuple[dict[str, Any], Figure]:
    """Train the UNet (Lightning writes the checkpoints to data/06_models); a summary of the run
    and the loss curve."""
    return train(augmented_frames.path, masked_frames.path, split, params, models_dir)
