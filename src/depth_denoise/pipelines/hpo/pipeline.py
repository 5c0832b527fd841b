"""Wiring of the hpo pipeline."""

from pathlib import Path
from typing import Any

from kedro.pipeline import Node, Pipeline

from depth_denoise.frames import FrameStore
from depth_denoise.model.search import search


def search_hyperparameters(augmented_frames: FrameStore, masked_frames: FrameStore, split: dict[str, list[str]],
                           models_dir: Path, train: dict[str, Any], hpo: dict[str, Any]) -> dict[str, Any]:
    """More trials of the resumable study; the best `train` overrides so far."""
    return search(augmented_frames.path, masked_frames.path, split, train, hpo, models_dir)


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(search_hyperparameters,
                 inputs=["augmented_frames", "masked_frames", "split", "models_dir", "params:train", "params:hpo"],
                 outputs="best_params", name="hpo"),
        ]
    )
