"""The train pipeline: the frame stores → a trained UNet in data/06_models."""

from depth_denoise.pipelines.train.pipeline import create_pipeline

__all__ = ["create_pipeline"]
