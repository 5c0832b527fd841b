"""Wiring of the evaluate pipeline."""

from kedro.pipeline import Node, Pipeline

from depth_denoise.pipelines.evaluate.nodes import box_plots, frame_figures, measure_frames, report_metrics, run_methods


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(run_methods, inputs=["masked_frames", "split", "model", "models_dir", "params:evaluate"],
                 outputs="predictions", name="run_methods"),
            Node(measure_frames, inputs=["masked_frames", "split", "predictions", "ground_truth", "recorded_rig"],
                 outputs="frame_metrics", name="measure"),
            Node(report_metrics, inputs=["frame_metrics", "model", "params:evaluate"], outputs="metrics",
                 name="report"),
            Node(box_plots, inputs="frame_metrics", outputs="box_plots", name="box_plots"),
            Node(frame_figures, inputs=["masked_frames", "split", "predictions", "params:evaluate"],
                 outputs=["sample_figure", "error_maps"], name="frame_figures"),
        ]
    )
