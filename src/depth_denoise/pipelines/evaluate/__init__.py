"""The evaluate pipeline: the model and the baselines on the test split → data/08_reporting."""

from depth_denoise.pipelines.evaluate.pipeline import create_pipeline

__all__ = ["create_pipeline"]
