"""Inference: a trained model denoising LQ frames at the camera's resolution (e.g. on a robot)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
from matplotlib.figure import Figure
from scipy import ndimage

from depth_denoise.errors import InputError
from depth_denoise.figures import color_limits, overlay
from depth_denoise.frames.lq import DenoisedStream, LqFrames
from depth_denoise.geometry import Camera, rescale
from depth_denoise.masking import LqMaskParams, lq_object_mask
from depth_denoise.model.inputs import network_input
from depth_denoise.model.module import load_model
from depth_denoise.params import check_choice, check_non_negative, parse_params


class Denoiser:
    """A trained `DenoiseModule` applied to one frame at a time: the images are scaled by
    `image_scale` (as in training) and the network's depth interpolated back to the frame's size.
    A residual model adds the LQ depth's fine band (the LQ depth less its image at the network's
    scale, interpolated: what that scale cannot see) shrunk towards 0 by `detail_threshold_mm`
    (soft thresholding, as in wavelet shrinkage: a small fine detail is the D435's noise, a large
    one an edge); 0 keeps all of it. An absolute model's depth is interpolated alone."""

    def __init__(self, checkpoint: Path, image_scale: float, backend: str = "torch",
                 exported: Path | None = None, detail_threshold_mm: float = 0.0) -> None:
        """`backend` torch runs the checkpoint's module; onnx runs `exported` (the same network
        exported by `depth-denoise export --format onnx`) with onnxruntime."""
        self.module = load_model(checkpoint).eval()
        self.image_scale = image_scale
        check_non_negative(detail_threshold_mm, "train.detail_threshold_mm")
        self.detail_threshold_mm = float(detail_threshold_mm)
        check_choice(backend, ("torch", "onnx"), "backend")
        self._session = None
        if backend == "onnx":
            import onnxruntime

            if exported is None or not Path(exported).is_file():
                raise InputError(f"{exported}: no exported model: `depth-denoise export --format onnx` writes it")
            self._session = onnxruntime.InferenceSession(str(exported), providers=["CPUExecutionProvider"])

    def _forward(self, x: torch.Tensor) -> np.ndarray:
        """The network's depth (h,w) mm for input (1,C,h,w), by the chosen backend."""
        if self._session is None:
            return self.module(x)[0, 0].float().cpu().numpy()
        return self._session.run(None, {self._session.get_inputs()[0].name: x.numpy()})[0][0, 0]

    @classmethod
    def from_summary(cls, summary: dict[str, Any], models_dir: Path) -> Denoiser:
        """The denoiser of a training run's summary (data/06_models/model.json): its checkpoint,
        which must be a file of `models_dir`, at its image scale."""
        source = Path(models_dir) / "model.json"
        if "image_scale" not in summary:
            raise InputError(f"{source}: no image_scale (written by an older version): train again")
        checkpoint = (Path(models_dir) / str(summary.get("checkpoint", ""))).resolve()
        if checkpoint.parent != Path(models_dir).resolve():
            raise InputError(f"{source}: checkpoint {summary.get('checkpoint')!r} is not a file of {models_dir}")
        return cls(checkpoint, summary["image_scale"], detail_threshold_mm=summary.get("detail_threshold_mm", 0.0))

    @property
    def needs_mask(self) -> bool:
        """Whether the model was trained with a mask channel (train.input_mask hq or lq)."""
        return bool(self.module.hparams.get("mask_channel", True))

    @torch.no_grad()
    def __call__(self, lq_rgb: np.ndarray, lq_depth: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """(H,W,3) uint8 RGB, (H,W) depth mm (NaN missing), (H,W) bool objects → (H,W) float32
        denoised depth in mm inside the mask (holes filled), NaN outside; a model without a mask
        channel denoises the whole frame (and `mask` is ignored)."""
        hparams, scale = self.module.hparams, self.image_scale
        if not self.needs_mask:
            mask = np.ones(lq_depth.shape, dtype=bool)
        elif mask is None:
            raise InputError("this model was trained with a mask channel (train.input_mask hq or lq): give it a mask")
        small_mask = rescale(mask, scale)
        rgb, depth = rescale(lq_rgb, scale), rescale(lq_depth, scale)
        channel = small_mask if self.needs_mask else None
        x = torch.from_numpy(network_input(rgb, depth, channel, hparams.depth_scale_mm, hparams.valid_channel))[None]
        x = x.to(self.module.device)
        depth = self._forward(x)
        # each pixel outside the mask takes its nearest inside value before interpolating, so the
        # objects' border never mixes with background
        nearest = tuple(ndimage.distance_transform_edt(~small_mask, return_distances=False, return_indices=True)) \
            if small_mask.any() else slice(None)
        size = lq_depth.shape[::-1]
        full = _upsample(depth[nearest], size)
        if hparams.residual:
            base = self.module.residual_base(x)[0, 0].float().cpu().numpy() * hparams.depth_scale_mm
            detail = _shrink(lq_depth - _upsample(base[nearest], size), self.detail_threshold_mm)
            full = np.where(np.isfinite(lq_depth), full + detail, full)
        return np.where(mask, full, np.nan).astype(np.float32)


def _upsample(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(h,w) → (H,W) = size[::-1], bilinear."""
    return cv2.resize(image.astype(np.float32), size, interpolation=cv2.INTER_LINEAR)


def _shrink(values: np.ndarray, threshold: float) -> np.ndarray:
    """Soft thresholding: each value moved `threshold` towards 0, and 0 within it (NaN stays)."""
    return np.copysign(np.maximum(np.abs(values) - np.float32(threshold), 0), values)


@dataclass(frozen=True)
class PredictParams:
    """`predict`: where the network's mask comes from on a D435 alone, and how many previews."""

    mask: str  # lq: the LQ-only mask (a model trained with a mask channel); none: a model without one
    previews: int  # side-by-side PNGs of the first frames

    def __post_init__(self) -> None:
        check_choice(self.mask, ("lq", "none"), "predict.mask")

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> PredictParams:
        """From `predict`; raises naming a missing, unknown or bad parameter."""
        return parse_params(cls, params, "predict")


def deployed_depth(denoiser: Callable[..., np.ndarray], rgb: np.ndarray, depth: np.ndarray,
                   mask: np.ndarray) -> np.ndarray:
    """(H,W) float32 mm: `denoiser`'s depth where it gives one (inside `mask`), the LQ `depth`
    unchanged elsewhere: what the chain on a D435 alone returns."""
    denoised = denoiser(rgb, depth, mask)
    return np.where(np.isfinite(denoised), denoised, depth).astype(np.float32)


def denoise_lq_frame(rgb: np.ndarray, depth: np.ndarray, camera: Camera, denoiser: Denoiser,
                     lq_params: LqMaskParams, mask_mode: str) -> tuple[np.ndarray, np.ndarray]:
    """One LQ-only frame (RGB (H,W,3) uint8, depth (H,W) mm, NaN missing) denoised without any HQ
    data: (depth (H,W) float32 mm, NaN invalid, the LQ depth where the mask leaves a pixel out;
    the mask the network denoised, (H,W) bool)."""
    if mask_mode == "none" and denoiser.needs_mask:
        raise InputError("predict.mask none needs a model trained with train.input_mask none (this one has a mask "
                         "channel): use predict.mask lq")
    if not denoiser.needs_mask:
        mask = np.ones(depth.shape, dtype=bool)
    else:
        mask = lq_object_mask(rgb, depth, camera, lq_params)
    return deployed_depth(denoiser, rgb, depth, mask), mask


def denoise_lq_frames(frames: LqFrames, camera: Camera, denoiser: Denoiser, lq_params: LqMaskParams,
                      mask_mode: str, frame_ids: list[str] | None = None) -> DenoisedStream:
    """Every frame of `frames` (or those of `frame_ids`) denoised by `denoise_lq_frame`, lazily;
    a frame whose size is not the camera's is refused naming it."""

    def results() -> Iterator[tuple[str, np.ndarray, np.ndarray]]:
        for frame_id in frame_ids:
            rgb, depth = frames.load(frame_id)
            if depth.shape != camera.shape:
                raise InputError(f"{frames.folder / frame_id}: the frame is {depth.shape[1]}x{depth.shape[0]} but the "
                                 f"LQ camera (data/01_raw/rig.yml or rig.lq) is {camera.width}x{camera.height}")
            yield frame_id, *denoise_lq_frame(rgb, depth, camera, denoiser, lq_params, mask_mode)

    frame_ids = frames.frame_ids if frame_ids is None else frame_ids
    if not frame_ids:
        raise InputError(f"{frames.folder}: no LQ frames (<id>.npz or <id>_color.png + <id>_depth.png)")
    return DenoisedStream(results(), len(frame_ids))


def preview_figure(rgb: np.ndarray, lq_depth: np.ndarray, denoised: np.ndarray, mask: np.ndarray,
                   frame_id: str) -> Figure:
    """LQ RGB with the network's mask, the LQ depth, the denoised depth (one color scale, mm) and
    their difference."""
    figure = Figure(figsize=(16, 4.2), layout="constrained")
    axes = figure.subplots(1, 4)
    axes[0].imshow(overlay(rgb, mask))
    axes[0].set_title(f"{frame_id}: LQ RGB and mask")
    low, high = color_limits([lq_depth[mask], denoised[mask]])
    for ax, image, title in ((axes[1], lq_depth, "LQ depth (mm)"), (axes[2], denoised, "denoised (mm)")):
        shown = ax.imshow(image, cmap="viridis", vmin=low, vmax=high)
        ax.set_title(title)
    figure.colorbar(shown, ax=list(axes[1:3]), fraction=0.02)
    change = axes[3].imshow(denoised - lq_depth, cmap="coolwarm", vmin=-20, vmax=20)
    axes[3].set_title("denoised − LQ (mm)")
    figure.colorbar(change, ax=axes[3], fraction=0.04)
    for ax in axes:
        ax.set_axis_off()
    return figure
