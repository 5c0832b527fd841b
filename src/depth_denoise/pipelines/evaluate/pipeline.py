"""Wiring of the evaluate pipeline."""

from kedro.pipeline import Node, Pipeline

from depth_denoise.pipelines.evaluate.nodes import box_plots, frame_figures, measure_frames, predict, report_metrics


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(predict, inputs=["masked_frames", "split", "model", "models_dir", "params:evaluate"],
                 outputs="predictions", name="predict"),
            Node(measure_frames, inputs=["masked_frames", "split", "predictions", "ground_truth", "recorded_rig"],
                 outputs="frame_metrics", name="measure"),
            Node(report_metrics, inputs=["frame_metrics", "model", "params:evaluate"], outputs="metrics",
                 name="report"),
            Node(box_plots, inputs="frame_metrics", outputs="box_plots", name="box_plots"),
            Node(frame_figures, inputs=["masked_frames", "split", "predictions", "params:evaluate"],
                 outputs=["sample_figure", "error_maps"], name="frame_figures"),
        ]
    )
