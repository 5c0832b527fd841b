"""The deployed chain on a D435 alone: the LQ-only mask, the denoiser inside it, the LQ depth
elsewhere; frame by frame."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Literal

import numpy as np

from depth_denoise.deploy.denoiser import Denoiser
from depth_denoise.errors import InputError
from depth_denoise.frames.lq import NO_LQ_FRAMES, DenoisedStream, LqFrames
from depth_denoise.geometry import Camera
from depth_denoise.masking import LqMaskParams, lq_object_mask
from depth_denoise.params import Section, number


@dataclass(frozen=True)
class PredictParams(Section):
    """`predict`: where the network's mask comes from on a D435 alone, and how many previews."""

    SECTION = "predict"

    mask: Literal["lq", "none"]  # lq: the LQ-only mask (a model trained with a mask channel); none: without one
    previews: int = number(minimum=0)  # side-by-side PNGs of the first frames


def deployed_depth(denoiser: Callable[..., np.ndarray], rgb: np.ndarray, depth: np.ndarray,
                   mask: np.ndarray | Future) -> np.ndarray:
    """(H,W) float32 mm: `denoiser`'s depth where it gives one (inside `mask`, or its `Future`),
    the LQ `depth` unchanged elsewhere: what the chain on a D435 alone returns."""
    return with_lq_depth(denoiser(rgb, depth, mask), depth)


def with_lq_depth(denoised: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """(H,W) float32 mm: the `denoised` depth where it has one, the LQ `depth` elsewhere."""
    merged = depth.astype(np.float32)  # a copy
    np.copyto(merged, denoised, where=np.isfinite(denoised))
    return merged


def denoise_lq_frame(rgb: np.ndarray, depth: np.ndarray, camera: Camera, denoiser: Denoiser,
                     lq_params: LqMaskParams, mask_mode: str) -> tuple[np.ndarray, np.ndarray]:
    """One LQ-only frame (RGB (H,W,3) uint8, depth (H,W) mm, NaN missing) denoised without any HQ
    data: (depth (H,W) float32 mm, NaN invalid, the LQ depth where the mask leaves a pixel out;
    the mask it gave the denoiser, (H,W) bool: the LQ-only mask, or the whole frame)."""
    if mask_mode == "none" and denoiser.needs_mask:
        raise InputError("predict.mask none needs a model trained with train.input_mask none (this one has a mask "
                         "channel): use predict.mask lq")
    if mask_mode == "none" or not denoiser.uses_mask:
        mask = np.ones(depth.shape, dtype=bool)
        return deployed_depth(denoiser, rgb, depth, mask), mask
    # on a thread of its own for this frame, while the network runs what does not read it (`Denoiser`)
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="lq-mask") as masking:
        mask = masking.submit(lq_object_mask, rgb, depth, camera, lq_params)
        return deployed_depth(denoiser, rgb, depth, mask), mask.result()


def denoise_lq_file(frames: LqFrames, frame_id: str, camera: Camera, denoiser: Denoiser, lq_params: LqMaskParams,
                    mask_mode: str) -> tuple[np.ndarray, np.ndarray]:
    """`denoise_lq_frame` of the frame `frame_id` of `frames`, refused naming it when its size is
    not the camera's."""
    rgb, depth = frames.load(frame_id)
    if depth.shape != camera.shape:
        raise InputError(f"{frames.folder / frame_id}: the frame is {depth.shape[1]}x{depth.shape[0]} but the "
                         f"LQ camera (data/01_raw/rig.yml or rig.lq) is {camera.width}x{camera.height}")
    return denoise_lq_frame(rgb, depth, camera, denoiser, lq_params, mask_mode)


def denoise_lq_frames(frames: LqFrames, camera: Camera, denoiser: Denoiser, lq_params: LqMaskParams,
                      mask_mode: str, frame_ids: list[str] | None = None) -> DenoisedStream:
    """Every frame of `frames` (or those of `frame_ids`) denoised by `denoise_lq_frame`, lazily;
    a frame whose size is not the camera's is refused naming it."""

    def results() -> Iterator[tuple[str, np.ndarray, np.ndarray]]:
        for frame_id in frame_ids:
            yield frame_id, *denoise_lq_file(frames, frame_id, camera, denoiser, lq_params, mask_mode)

    frame_ids = frames.frame_ids if frame_ids is None else frame_ids
    if not frame_ids:
        raise InputError(f"{frames.folder}: {NO_LQ_FRAMES}")
    return DenoisedStream(results(), len(frame_ids))
