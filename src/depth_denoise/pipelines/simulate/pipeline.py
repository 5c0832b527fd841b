"""Wiring of the simulate pipeline."""

from kedro.pipeline import Node, Pipeline

from depth_denoise.pipelines.simulate.nodes import simulate_calibration, simulate_frames, simulate_ground_truth

INPUTS = ["params:simulate", "params:rig", "params:dataset.calibration.board"]


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(simulate_frames, inputs=INPUTS, outputs=["raw_frames", "recorded_rig"], name="simulate_frames"),
            Node(simulate_calibration, inputs=INPUTS, outputs="calibration_frames", name="simulate_calibration"),
            Node(simulate_ground_truth, inputs=INPUTS, outputs=["ground_truth", "true_extrinsic"],
                 name="simulate_ground_truth"),
        ]
    )
