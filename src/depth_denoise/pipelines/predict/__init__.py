"""The predict pipeline: LQ-only frames (no HQ camera) → denoised depth."""

from depth_denoise.pipelines.predict.pipeline import create_pipeline

__all__ = ["create_pipeline"]
