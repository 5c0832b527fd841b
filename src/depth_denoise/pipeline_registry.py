"""Project pipelines."""

from kedro.framework.project import find_pipelines
from kedro.pipeline import Pipeline

#: the pipelines `kedro run` runs, in order
DEFAULT = ("simulate", "dataset", "train", "evaluate")


def register_pipelines() -> dict[str, Pipeline]:
    """`simulate` (sim rig → data/01_raw), `dataset` (raw → augmented frames), `train`,
    `evaluate` (test split → data/08_reporting); the default runs them in order; `hpo` searches
    hyperparameters; `predict` denoises LQ-only frames (data/01_raw/lq_frames). Each is found in
    `pipelines/<name>/`; `kedro run --pipeline NAME` imports only that one (Kedro's selective
    loading), so the dataset stages start without torch."""
    pipelines = find_pipelines(raise_errors=True)
    if all(name in pipelines for name in DEFAULT):
        pipelines["__default__"] = sum(pipelines[name] for name in DEFAULT)
    return pipelines
