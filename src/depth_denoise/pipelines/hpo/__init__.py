"""The hpo pipeline: random hyperparameter search with Optuna."""

from depth_denoise.pipelines.hpo.pipeline import create_pipeline

__all__ = ["create_pipeline"]
