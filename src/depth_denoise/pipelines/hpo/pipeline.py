"""Wiring of the hpo pipeline."""

from kedro.pipeline import Node, Pipeline

from depth_denoise.pipelines.hpo.nodes import search_hyperparameters


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(search_hyperparameters,
                 inputs=["augmented_frames", "masked_frames", "split", "models_dir", "params:train", "params:hpo"],
                 outputs="best_params", name="hpo"),
        ]
    )
