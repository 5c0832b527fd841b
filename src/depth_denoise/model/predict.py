"""Inference: a trained model denoising LQ frames at the camera's resolution (e.g. on a robot)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch
from scipy import ndimage

from depth_denoise.errors import InputError
from depth_denoise.model.inputs import network_input, rescale
from depth_denoise.model.module import load_model


class Denoiser:
    """A trained `DenoiseModule` applied to one frame at a time: the images are scaled by
    `image_scale` (as in training) and the result brought back to the frame's size. A residual
    model's correction is interpolated and added to the full-size LQ depth (its detail kept); an
    absolute model's depth is interpolated."""

    def __init__(self, checkpoint: Path, image_scale: float) -> None:
        self.module = load_model(checkpoint).eval()
        self.image_scale = image_scale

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
        depth = self.module(x)[0, 0].float().cpu().numpy()
        # each pixel outside the mask takes its nearest inside value before interpolating, so the
        # objects' border never mixes with background
        nearest = tuple(ndimage.distance_transform_edt(~small_mask, return_distances=False, return_indices=True)) \
            if small_mask.any() else slice(None)
        size = lq_depth.shape[::-1]
        full = _upsample(depth[nearest], size)
        if hparams.residual:
            base = self.module.residual_base(x)[0, 0].float().cpu().numpy() * hparams.depth_scale_mm
            full = np.where(np.isfinite(lq_depth), lq_depth + _upsample((depth - base)[nearest], size), full)
        return np.where(mask, full, np.nan).astype(np.float32)


def _upsample(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(h,w) → (H,W) = size[::-1], bilinear."""
    return cv2.resize(image.astype(np.float32), size, interpolation=cv2.INTER_LINEAR)
