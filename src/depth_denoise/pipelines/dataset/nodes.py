"""Nodes of the dataset pipeline: thin adapters from catalog entries and parameters to the library."""

from __future__ import annotations

import logging
from typing import Any

from matplotlib.figure import Figure

from depth_denoise.augmentation import (
    AugmentParams,
    SplitParams,
    augment_store,
    augmented_id,
    source_id,
    split_frame_ids,
)
from depth_denoise.augmentation.plots import pair_figure
from depth_denoise.calibration import CalibrationParams, calibrate
from depth_denoise.calibration.plots import residual_figure
from depth_denoise.frames import FrameStore, FrameStream, RawFrames
from depth_denoise.frames.align import Alignment, AlignParams, align_store
from depth_denoise.masking import LqMaskParams, MaskParams, mask_store
from depth_denoise.masking.plots import mask_figure
from depth_denoise.model.params import TrainParams
from depth_denoise.parallel import Parallel
from depth_denoise.rig.configuration import rig_cameras, rig_depth_stream, rig_extrinsic

logger = logging.getLogger(__name__)


def calibrate_extrinsic(calibration_frames: RawFrames, recorded_rig: dict[str, Any] | None, rig: dict[str, Any],
                        calibration_params: dict[str, Any]) -> tuple[dict[str, Any], Figure]:
    """The HQ → LQ extrinsic from the ChArUco captures, or `rig.extrinsic` when there are none;
    and a figure of the corner residuals."""
    params = CalibrationParams.from_params(calibration_params)
    frame_ids = calibration_frames.frame_ids
    if not frame_ids:
        logger.info("No calibration captures in %s: passing parameter rig.extrinsic on", calibration_frames.folder)
        return {"T_lq_from_hq": rig_extrinsic(rig).tolist(), "method": "rig.extrinsic", "rmse_mm": None,
                "num_points": 0, "num_frames": 0}, residual_figure(None)
    lq, hq = rig_cameras(rig, recorded_rig)
    result = calibrate(((frame_id, calibration_frames.load(frame_id)) for frame_id in frame_ids), lq, hq, params)
    logger.info("Extrinsic by %s from %d captures: corner RMSE %.2f mm", result.method, result.num_frames,
                result.rmse_mm)
    return result.to_json(), residual_figure(result)


def align_frames(raw_frames: RawFrames, extrinsic: dict[str, Any] | None, recorded_rig: dict[str, Any] | None,
                 rig: dict[str, Any], align_params: dict[str, Any], calibration_params: dict[str, Any],
                 workers: int | None, cluster: str | None) -> FrameStream:
    """Align every raw pair's HQ frame into the LQ view (streamed to the frame store), with an
    extrinsic that passed the calibration gate."""
    params = AlignParams.from_params(align_params)
    lq, hq = rig_cameras(rig, recorded_rig)
    T = rig_extrinsic(rig, extrinsic, CalibrationParams.from_params(calibration_params).max_rmse_mm)
    source = f"data/02_aligned/extrinsic.json ({extrinsic.get('method')})" if extrinsic else "parameter rig.extrinsic"
    logger.info("Aligning %d pairs with the extrinsic from %s", len(raw_frames.frame_ids), source)
    alignment = Alignment.from_params(lq, hq, T, params, rig_depth_stream(rig, recorded_rig))
    return align_store(raw_frames, alignment, params, Parallel.from_params(workers, cluster))


def mask_frames(aligned_frames: FrameStore, mask_params: dict[str, Any], lq_mask_params: dict[str, Any],
                workers: int | None, cluster: str | None) -> FrameStream:
    """Find the objects of every aligned frame, from the HQ frame and from the LQ frame alone
    (streamed to the masked frame store)."""
    return mask_store(aligned_frames, MaskParams.from_params(mask_params), LqMaskParams.from_params(lq_mask_params),
                      Parallel.from_params(workers, cluster))


def mask_overlays(masked_frames: FrameStore, count: int) -> dict[str, Figure]:
    """Figures of the first `count` masked frames, by frame id."""
    return {frame_id: mask_figure(masked_frames[index], frame_id)
            for index, frame_id in enumerate(masked_frames.frame_ids[:count])}


def split_frames(masked_frames: FrameStore, split_params: dict[str, Any]) -> dict[str, list[str]]:
    """Train / val / test lists of source frame ids (frames with an empty mask left out)."""
    params = SplitParams.from_params(split_params)
    usable = masked_frames.usable_frame_ids
    result = split_frame_ids(usable, params.fractions, params.seed, params.train_frames)
    logger.info("Split %d frames (%d empty left out): train %d, val %d, test %d, test_unseen %d", len(usable),
                len(masked_frames.empty_frames),
                *(len(result[name]) for name in ("train", "val", "test", "test_unseen")))
    return {**result, "masked_store": masked_frames.store_id}


def augment_frames(masked_frames: FrameStore, split: dict[str, list[str]], augment_params: dict[str, Any],
                   train_params: dict[str, Any], workers: int | None, cluster: str | None) -> FrameStream:
    """Each training pair and K random rigid motions of it in 3D at the training's scale (streamed
    to the augmented store; with train.online_augmentation only their parameters, for the
    training to draw them)."""
    train = TrainParams.from_params(train_params)
    return augment_store(masked_frames, split, AugmentParams.from_params(augment_params), train.store_scale,
                         train.online_augmentation, Parallel.from_params(workers, cluster))


def augmentation_figures(augmented_frames: FrameStore, count: int) -> dict[str, Figure]:
    """Figures of the first `count` training sources beside their first augmentation."""
    sources = [frame_id for frame_id in augmented_frames.frame_ids if source_id(frame_id) == frame_id][:count]
    figures = {}
    for frame_id in sources:
        first = augmented_id(frame_id, 1)
        if first in augmented_frames.frame_ids:
            figures[frame_id] = pair_figure(augmented_frames.frame(frame_id),
                                            augmented_frames.frame(first), frame_id, first)
    return figures
