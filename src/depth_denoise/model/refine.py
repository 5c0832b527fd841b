"""The full-resolution refinement head: the coarse network's correction brought to the camera's
resolution and the LQ depth's fine band learned instead of soft-thresholded.

All depths here are in the network's unit (metres with `depth_scale_mm` 1000). The coarse
network runs at `image_scale`; at the full size (H,W) the head sees the RGB, the mask, where
the LQ depth is valid, the fine band (the LQ depth less the coarse base, upsampled), that band
soft-thresholded (the fixed chain's band) and the coarse correction, and predicts what the
fixed chain misses. Its last layer starts at zero, so an untrained head is the fixed chain.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from depth_denoise.geometry import objects_box

#: the head's band features in units of this (mm → about 1 for an edge's error)
BAND_UNIT_MM = 10.0
#: the head's convolutions: 3x3, dilated so that its receptive field spans 31 px
DILATIONS = (1, 2, 4, 8)
#: how far from a pixel the head's output there reads its input, px
REACH_PX = sum(DILATIONS)
#: the head's input channels: RGB, mask, valid, band, shrunk band, coarse correction
HEAD_INPUTS = 8


def soft_threshold(values: torch.Tensor, threshold: float) -> torch.Tensor:
    """Each value moved `threshold` towards 0, and 0 within it."""
    return torch.sign(values) * F.relu(values.abs() - threshold)


def masked_mean(values: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
    """(B,1,1,1): the mean of `values` (B,1,h,w) weighted by `weights` (0/1, bool or float), 0 where
    no weight."""
    return (values * weights).sum(dim=(2, 3), keepdim=True) / weights.sum(dim=(2, 3), keepdim=True).clamp(min=1)


def _interpolation(first: torch.Tensor, count: int, source: int, frame: torch.Tensor) -> torch.Tensor:
    """(count, source): the weights of bilinear interpolation along one axis (`F.interpolate`'s,
    align_corners False) from `source` px to `frame` px, for the `count` output pixels from
    `first` on (two per row, summing to 1)."""
    target = torch.arange(count, device=frame.device) + first
    position = ((target.float() + 0.5) * (source / frame.float()) - 0.5).clamp(min=0)
    lower = position.floor()
    weight = (position - lower)[:, None]
    lower = lower.long()[:, None]
    pixels = torch.arange(source, device=frame.device)[None]
    upper = (lower + 1).clamp(max=source - 1)
    return (pixels == lower) * (1 - weight) + (pixels == upper) * weight


def upsample(values: torch.Tensor, shape: tuple[int, int], window: torch.Tensor | None = None) -> torch.Tensor:
    """(B,K,h,w) → (B,K,*shape): `values` interpolated bilinearly (`F.interpolate`'s, align_corners
    False) to a frame of `shape`, or with `window` (4,) int64 (top, left, frame height, frame
    width) to that frame at the pixels of its window of `shape` only: the whole frame's values
    there, by two small matrix products, without computing the rest."""
    if window is None:
        return F.interpolate(values, size=shape, mode="bilinear", align_corners=False)
    rows = _interpolation(window[0], shape[0], values.shape[-2], window[2])
    columns = _interpolation(window[1], shape[1], values.shape[-1], window[3])
    return rows @ (values @ columns.T)


def masked_upsample(values: torch.Tensor, mask: torch.Tensor, size: tuple[int, int], fallback: torch.Tensor,
                    window: torch.Tensor | None = None) -> torch.Tensor:
    """(B,1,h,w) values → (B,1,H,W) = size, `upsample`d (to the whole frame, or its `window`) over
    the pixels of `mask` (B,1,h,w) 0/1 only (normalized interpolation: the objects' border never
    mixes with background); `fallback` (B,1,1,1) where no masked pixel is near."""
    weight = upsample(mask, size, window)
    spread = upsample(values * mask, size, window)
    near = weight > 1e-3
    return torch.where(near, spread / weight.clamp(min=1e-3), fallback)


def windows(region: torch.Tensor, margin: int) -> list[tuple[slice, slice] | None]:
    """Each sample's bounding box of `region` (B,1,H,W) bool, `margin` px wider on every side
    (within the image, `objects_box`) as (rows, columns); None where the sample's region is empty."""
    boxes: list[tuple[slice, slice] | None] = []
    for sample in region[:, 0].cpu().numpy():
        if not sample.any():
            boxes.append(None)
            continue
        left, top, width, height = objects_box(sample, margin)
        boxes.append((slice(top, top + height), slice(left, left + width)))
    return boxes


class RefineHead(nn.Module):
    """(B, HEAD_INPUTS, H, W) features → (B,1,H,W) correction in `BAND_UNIT_MM`: dilated 3x3
    convolutions of `channels` maps with ReLU, then a 1x1 output that starts at zero."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        inputs = HEAD_INPUTS
        for dilation in DILATIONS:
            layers += [nn.Conv2d(inputs, channels, 3, padding=dilation, dilation=dilation), nn.ReLU(inplace=True)]
            inputs = channels
        self.body = nn.Sequential(*layers)
        self.out = nn.Conv2d(channels, 1, 1)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        # channels-last: PyTorch's CPU convolutions of this width run about twice as fast so
        return self.out(self.body(features.contiguous(memory_format=torch.channels_last)))

    def within(self, features: torch.Tensor, region: torch.Tensor) -> torch.Tensor:
        """The head's output (B,1,H,W) on each sample's `windows` of `region` (B,1,H,W) bool
        `REACH_PX` wider, 0 elsewhere: inside the region the same as on the whole frame, for the
        pixels of its box only (what training needs: the loss reads the region alone)."""
        output = features.new_zeros(features.shape[0], 1, *features.shape[2:])
        for index, box in enumerate(windows(region, REACH_PX)):
            if box is not None:
                output[index:index + 1, :, box[0], box[1]] = self(features[index:index + 1, :, box[0], box[1]])
        return output
