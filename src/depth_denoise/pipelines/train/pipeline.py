"""Wiring of the train pipeline."""

from kedro.pipeline import Node, Pipeline

from depth_denoise.pipelines.train.nodes import train_model


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(train_model, inputs=["augmented_frames", "masked_frames", "split", "models_dir", "params:train"],
                 outputs=["model", "training_loss_plot"], name="train"),
        ]
    )
