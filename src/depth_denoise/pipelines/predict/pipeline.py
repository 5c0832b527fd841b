"""Wiring of the predict pipeline."""

from kedro.pipeline import Node, Pipeline

from depth_denoise.pipelines.predict.nodes import denoise_frames, preview_frames


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(denoise_frames,
                 inputs=["lq_frames", "recorded_rig", "params:rig", "model", "models_dir", "params:dataset.lq_mask",
                         "params:predict"],
                 outputs="denoised_frames", name="denoise"),
            Node(preview_frames, inputs=["lq_frames", "denoised_frames", "params:predict"], outputs="predict_previews",
                 name="predict_previews"),
        ]
    )
