"""The deployed chain (above `model/` and `masking/`): the trained network at the camera's
resolution, the LQ-only mask around it, previews and the exported network."""

from depth_denoise.deploy.chain import PredictParams, denoise_lq_frame, denoise_lq_frames, deployed_depth
from depth_denoise.deploy.denoiser import Denoiser
from depth_denoise.deploy.export import FORMATS, export, network_size
from depth_denoise.deploy.preview import preview_figure

__all__ = ["FORMATS", "Denoiser", "PredictParams", "denoise_lq_frame", "denoise_lq_frames", "deployed_depth",
           "export", "network_size", "preview_figure"]
