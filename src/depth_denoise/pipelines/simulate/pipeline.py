"""Wiring of the simulate pipeline."""

from kedro.pipeline import Node, Pipeline

from depth_denoise.pipelines.simulate.nodes import simulate_frames


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(
                simulate_frames,
                inputs=["params:simulate", "params:rig", "params:simulate.workers"],
                outputs=["raw_frames", "recorded_rig"],
                name="simulate",
            ),
        ]
    )
