"""The dataset pipeline: raw frame pairs → aligned frames."""

from depth_denoise.pipelines.dataset.pipeline import create_pipeline

__all__ = ["create_pipeline"]
