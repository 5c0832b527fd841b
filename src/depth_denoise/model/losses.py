"""Masked losses (paper eq. 4): over pixels inside the mask where the target has depth."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from depth_denoise.errors import InputError


def _valid(target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    return mask & torch.isfinite(target)


def masked_loss(prediction: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, kind: str = "l1",
                huber_delta: float = 1.0) -> torch.Tensor:
    """Mean of the per-pixel loss `kind` (l1, l2, huber) over valid pixels: sum(loss · m) / sum(m)
    with m = mask ∧ finite(target); tensors (B,1,H,W), mask bool. 0 when no pixel is valid."""
    valid = _valid(target, mask)
    difference = torch.where(valid, prediction - torch.nan_to_num(target), torch.zeros_like(prediction))
    if kind == "l1":
        per_pixel = difference.abs()
    elif kind == "l2":
        per_pixel = difference**2
    elif kind == "huber":
        per_pixel = F.huber_loss(difference, torch.zeros_like(difference), reduction="none", delta=huber_delta)
    else:
        raise InputError(f"parameter train.model.loss must be l1, l2 or huber, got {kind!r}")
    return (per_pixel * valid).sum() / valid.sum().clamp(min=1)
