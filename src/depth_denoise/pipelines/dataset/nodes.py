"""Nodes of the dataset pipeline."""

from __future__ import annotations

import logging
from typing import Any

from matplotlib.figure import Figure

from depth_denoise.augmentation import AugmentParams, Augmenter, split_frame_ids
from depth_denoise.calibration import calibrate
from depth_denoise.calibration.plots import residual_figure
from depth_denoise.frames import FrameStore, FrameStream, RawFrames
from depth_denoise.frames.align import OUTPUT_MODES, Alignment
from depth_denoise.geometry import overlap_box
from depth_denoise.masking import FrameMasker, MaskParams
from depth_denoise.augmentation.plots import pair_figure
from depth_denoise.masking.plots import mask_figure
from depth_denoise.parallel import ordered_map, resolve_workers
from depth_denoise.rig.cameras import rig_cameras, rig_extrinsic

logger = logging.getLogger(__name__)


def calibrate_extrinsic(
    calibration_frames: RawFrames,
    recorded_rig: dict[str, Any] | None,
    rig: dict[str, Any],
    calibration: dict[str, Any],
) -> tuple[dict[str, Any], Figure]:
    """The HQ → LQ extrinsic from the ChArUco captures, or `rig.extrinsic` when there are none;
    and a figure of the corner residuals."""
    frame_ids = calibration_frames.frame_ids
    if not frame_ids:
        logger.info("No calibration captures in %s: passing parameter rig.extrinsic on", calibration_frames.folder)
        T = rig_extrinsic(rig)
        return {"T_lq_from_hq": T.tolist(), "method": "rig.extrinsic", "rmse_mm": None, "num_points": 0,
                "num_frames": 0}, residual_figure(None)
    lq, hq = rig_cameras(rig, recorded_rig)
    captures = ((frame_id, calibration_frames.load(frame_id)) for frame_id in frame_ids)
    result = calibrate(captures, lq, hq, calibration["board"], calibration)
    logger.info("Extrinsic by %s from %d captures: corner RMSE %.2f mm", result.method, result.num_frames,
                result.rmse_mm or float("nan"))
    return result.to_json(), residual_figure(result)


def align_frames(
    raw_frames: RawFrames,
    extrinsic: dict[str, Any] | None,
    recorded_rig: dict[str, Any] | None,
    rig: dict[str, Any],
    align: dict[str, Any],
    workers: int | None,
) -> FrameStream:
    """Align every raw pair's HQ frame into the LQ view (streamed to the frame store)."""
    frame_ids = raw_frames.frame_ids
    if not frame_ids:
        raise ValueError(f"{raw_frames.folder}: no raw frame pairs (<frame_id>.npz) to align")
    lq, hq = rig_cameras(rig, recorded_rig)
    T = rig_extrinsic(rig, extrinsic)
    source = f"data/02_aligned/extrinsic.json ({extrinsic.get('method')})" if extrinsic else "parameter rig.extrinsic"
    logger.info("Aligning %d pairs with the extrinsic from %s", len(frame_ids), source)
    mode = align.get("output", "full")
    if mode not in OUTPUT_MODES:
        raise ValueError(f"parameter dataset.align.output must be one of {OUTPUT_MODES}, got {mode!r}")
    box = overlap_box(hq, lq, T, tuple(align["overlap_depth_range_m"])) if mode == "overlap" else None
    alignment = Alignment(lq=lq, hq=hq, T_lq_from_hq=T, box=box)
    paths = [raw_frames.path(frame_id) for frame_id in frame_ids]
    frames = ordered_map(alignment.align_file, paths, resolve_workers(workers))
    return FrameStream(frame_ids=frame_ids, lq_camera=alignment.output_camera, extrinsic=T, frames=frames)


def mask_frames(aligned_frames: FrameStore, mask: dict[str, Any], workers: int | None) -> FrameStream:
    """Find the objects of every aligned frame (streamed to the masked frame store); a frame
    without any is kept with an empty mask, flagged in `empty_frames` and logged."""
    params = MaskParams.from_params(mask)
    ids = aligned_frames.frame_ids
    masked = ordered_map(FrameMasker(aligned_frames.path, params), range(len(ids)), resolve_workers(workers))

    def logged():
        for frame_id, frame in zip(ids, masked):
            if not frame.mask.any():
                logger.warning("Frame %s: no object found, its mask is empty (left out of training)", frame_id)
            yield frame

    return FrameStream(frame_ids=ids, lq_camera=aligned_frames.lq_camera, extrinsic=aligned_frames.extrinsic,
                       frames=logged(), with_mask=True)


def mask_overlays(masked_frames: FrameStore, count: int) -> dict[str, Figure]:
    """Figures of the first `count` masked frames, by frame id."""
    return {frame_id: mask_figure(masked_frames[k], frame_id) for k, frame_id in enumerate(masked_frames.frame_ids[:count])}


def split_frames(masked_frames: FrameStore, split: dict[str, Any]) -> dict[str, list[str]]:
    """Train / val / test lists of source frame ids (frames with an empty mask left out)."""
    empty = set(masked_frames.attrs.get("empty_frames", []))
    usable = [frame_id for frame_id in masked_frames.frame_ids if frame_id not in empty]
    result = split_frame_ids(usable, split["fractions"], split["seed"])
    logger.info("Split %d frames (%d empty left out): train %d, val %d, test %d", len(usable), len(empty),
                *(len(result[name]) for name in ("train", "val", "test")))
    return result


def augment_frames(masked_frames: FrameStore, split: dict[str, list[str]], augment: dict[str, Any],
                   workers: int | None) -> FrameStream:
    """Each training pair and K random rigid motions of it in 3D (streamed to the augmented
    store as `<id>` and `<id>_aug<k>`); validation and test frames never enter it."""
    params = AugmentParams.from_params(augment)
    sources = [masked_frames.index(frame_id) for frame_id in split["train"]]
    tasks = [(index, k) for index in sources for k in range(params.num_augmentations + 1)]
    ids = [masked_frames.frame_ids[index] + (f"_aug{k}" if k else "") for index, k in tasks]
    results = ordered_map(Augmenter(masked_frames.path, params), tasks, resolve_workers(workers))

    def logged():
        for frame_id, (frame, moved) in zip(ids, results):
            if not moved:
                logger.warning("%s: every draw of %d moved the objects out of view; the source is used as is",
                               frame_id, params.max_tries)
            yield frame

    return FrameStream(frame_ids=ids, lq_camera=masked_frames.lq_camera, extrinsic=masked_frames.extrinsic,
                       frames=logged(), with_mask=True)


def augmentation_figures(augmented_frames: FrameStore, count: int) -> dict[str, Figure]:
    """Figures of the first `count` training sources beside their first augmentation."""
    sources = [frame_id for frame_id in augmented_frames.frame_ids if "_aug" not in frame_id][:count]
    figures = {}
    for frame_id in sources:
        first = f"{frame_id}_aug1"
        if first in augmented_frames.frame_ids:
            figures[frame_id] = pair_figure(augmented_frames.frame(frame_id),
                                            augmented_frames.frame(first), frame_id, first)
    return figures
