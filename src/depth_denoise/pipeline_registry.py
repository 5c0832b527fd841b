"""Project pipelines."""

from kedro.pipeline import Pipeline

from depth_denoise.pipelines import dataset, evaluate, hpo, predict, simulate, train


def register_pipelines() -> dict[str, Pipeline]:
    """`simulate` (sim rig → data/01_raw), `dataset` (raw → augmented frames), `train`,
    `evaluate` (test split → data/08_reporting); the default runs them in order; `hpo` searches
    hyperparameters; `predict` denoises LQ-only frames (data/01_raw/lq_frames)."""
    pipelines = {"simulate": simulate.create_pipeline(), "dataset": dataset.create_pipeline(),
                 "train": train.create_pipeline(), "evaluate": evaluate.create_pipeline(), "hpo": hpo.create_pipeline(),
                 "predict": predict.create_pipeline()}
    pipelines["__default__"] = sum(pipelines[name] for name in ("simulate", "dataset", "train", "evaluate"))
    return pipelines
