"""depth_denoise: denoise low-quality RGB-D depth with a UNet trained on aligned HQ captures."""

__version__ = "0.1.0"
