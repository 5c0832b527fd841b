"""Project pipelines."""

from kedro.pipeline import Pipeline

from depth_denoise.pipelines import dataset, simulate


def register_pipelines() -> dict[str, Pipeline]:
    """`simulate` (sim rig → data/01_raw), `dataset` (raw → aligned); default: both in order."""
    pipelines = {"simulate": simulate.create_pipeline(), "dataset": dataset.create_pipeline()}
    pipelines["__default__"] = pipelines["simulate"] + pipelines["dataset"]
    return pipelines
