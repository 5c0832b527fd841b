"""Nodes of the hpo pipeline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from depth_denoise.frames import FrameStore
from depth_denoise.model.hpo import HpoParams, search
from depth_denoise.model.params import TrainParams
from depth_denoise.tracking import active_run


def search_hyperparameters(augmented_frames: FrameStore, masked_frames: FrameStore, split: dict[str, list[str]],
                           models_dir: Path, train_params: dict[str, Any],
                           hpo_params: dict[str, Any]) -> dict[str, Any]:
    """More trials of the resumable study (each a child of the run's MLflow run where it is
    tracked); the best `train` overrides so far."""
    return search(augmented_frames, masked_frames, split, TrainParams.from_params(train_params),
                  HpoParams.from_params(hpo_params), models_dir, active_run())
