"""Nodes of the predict pipeline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from depth_denoise.deploy import Denoiser, PredictParams, denoise_lq_frames, preview_figure
from depth_denoise.frames import NpzFolder
from depth_denoise.frames.lq import DenoisedStream, LqFrames
from depth_denoise.masking import LqMaskParams
from depth_denoise.rig.configuration import rig_cameras


def denoise_frames(lq_frames: LqFrames, recorded_rig: dict[str, Any] | None, rig: dict[str, Any],
                   model: dict[str, Any], models_dir: Path, lq_mask_params: dict[str, Any],
                   predict_params: dict[str, Any]) -> DenoisedStream:
    """Every LQ-only frame denoised by the trained model, without HQ data (streamed to
    data/07_model_output/denoised)."""
    lq, _ = rig_cameras(rig, recorded_rig)
    return denoise_lq_frames(lq_frames, lq, Denoiser.from_summary(model, models_dir),
                             LqMaskParams.from_params(lq_mask_params), PredictParams.from_params(predict_params).mask)


def preview_frames(lq_frames: LqFrames, denoised_frames: NpzFolder,
                   predict_params: dict[str, Any]) -> dict[str, Figure]:
    """Side-by-side previews of the first few frames (data/08_reporting/predict)."""
    count = PredictParams.from_params(predict_params).previews
    figures = {}
    for frame_id in lq_frames.frame_ids[:count]:
        result = denoised_frames.load(frame_id)
        figures[frame_id] = preview_figure(*lq_frames.load(frame_id), result["depth"], result["mask"], frame_id)
    return figures
