"""The simulate pipeline: the simulated rig → data/01_raw."""

from depth_denoise.pipelines.simulate.pipeline import create_pipeline

__all__ = ["create_pipeline"]
