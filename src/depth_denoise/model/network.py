"""The denoising network as a plain torch module (UNet, residual base, refinement head) and its
loading from a training checkpoint: what the deployed chain runs, without Lightning."""

from __future__ import annotations

import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from depth_denoise.errors import InputError, StageInputError
from depth_denoise.model.inputs import DEPTH_CHANNEL, MASK_CHANNEL, input_channels
from depth_denoise.model.refine import BAND_UNIT_MM, RefineHead, masked_mean, masked_upsample, soft_threshold
from depth_denoise.model.unet import UNet

#: what a refined model adds to the coarse base (`DenoiseNetwork.refined`); the ablations leave parts out
REFINED_PARTS = ("correction", "band", "head")
#: the keyword arguments of `DenoiseNetwork`, with the value a checkpoint of an older version lacking one meant
ARCHITECTURE = {"channels": 32, "bilinear": True, "input_skips": True, "relu_output": True, "valid_channel": False,
                "residual": True, "depth_scale_mm": 1000.0, "mask_channel": True, "refine_channels": 0,
                "detail_threshold_mm": 0.0, "max_correction_mm": None}
#: the prefix of the network's weights in a checkpoint (`DenoiseModule.network`); older ones have none
CHECKPOINT_PREFIX = "network."


class DenoiseNetwork(nn.Module):
    """(LQ RGB-D + mask) → denoised depth in mm. `residual`: the UNet predicts a correction added
    to the LQ depth instead of the depth itself; `relu_output`: depth is clamped at 0.
    `refine_channels` > 0 (a residual model): a `RefineHead` of that width at the camera's
    resolution, with the fine band soft-thresholded by `detail_threshold_mm` as its start.
    `max_correction_mm` (a residual model; None: unbounded): the UNet's correction saturates
    smoothly at this magnitude (tanh), so it can fix a unit's bias but not invent a surface."""

    def __init__(self, channels: int, bilinear: bool, input_skips: bool, relu_output: bool, valid_channel: bool,
                 residual: bool, depth_scale_mm: float, mask_channel: bool, refine_channels: int,
                 detail_threshold_mm: float, max_correction_mm: float | None) -> None:
        super().__init__()
        self.channels, self.relu_output, self.valid_channel = channels, relu_output, valid_channel
        self.residual, self.depth_scale_mm, self.mask_channel = residual, depth_scale_mm, mask_channel
        self.detail_threshold_mm, self.max_correction_mm = detail_threshold_mm, max_correction_mm
        self.net = UNet(in_channels=input_channels(valid_channel, mask_channel), channels=channels, bilinear=bilinear,
                        input_skips=input_skips)
        if residual:  # start from the identity: the LQ depth itself, corrected as training goes
            torch.nn.init.zeros_(self.net.out.weight)
            torch.nn.init.zeros_(self.net.out.bias)
        self.head = RefineHead(refine_channels) if refine_channels else None

    @property
    def refines(self) -> bool:
        """Whether the model has a refinement head (and takes the full-size input too)."""
        return self.head is not None

    def forward(self, x: torch.Tensor, full: torch.Tensor | None = None,
                window: torch.Tensor | None = None) -> torch.Tensor:
        """x (B,C,h,w) from `network_input` at the network's scale → depth (B,1,h,w) mm; a refined
        model also takes `full` (B,C',H',W'), `network_input` at the camera's size without the
        valid channel, of the whole frame or of its `window` (`refined_terms`), and gives
        (B,1,H',W') mm (`refined`)."""
        if self.refines:
            if full is None:
                raise InputError("this model has a refinement head (train.model.refine_channels): give it the "
                                 "full-size input as well")
            return self.refined(x, full, window=window)
        depth = (self.correction(x) if self.residual else self.net(x)) * self.depth_scale_mm
        if self.residual:
            depth = depth + self.residual_base(x) * self.depth_scale_mm
        return F.relu(depth) if self.relu_output else depth

    def correction(self, x: torch.Tensor) -> torch.Tensor:
        """(B,1,h,w): a residual model's correction of the LQ depth in the network's unit, the
        UNet's output saturated at `max_correction_mm`."""
        correction = self.net(x)
        if self.max_correction_mm is None:
            return correction
        bound = self.max_correction_mm / self.depth_scale_mm
        return bound * torch.tanh(correction / bound)

    def coarse(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """A refined model's coarse terms at the network's scale, (B,1,h,w) each in the network's
        unit: the `residual_base` and the `correction` (all that reads the UNet; what a refined
        model's full-size part starts from, `refined_terms`)."""
        return self.residual_base(x), self.correction(x)

    def residual_base(self, x: torch.Tensor) -> torch.Tensor:
        """(B,1,H,W): the LQ depth channel, its holes inside the mask filled with the mean LQ
        depth of the image's objects (what the correction starts from)."""
        depth = x[:, DEPTH_CHANNEL:DEPTH_CHANNEL + 1]
        if self.mask_channel:
            mask = x[:, MASK_CHANNEL:MASK_CHANNEL + 1] > 0
        else:
            mask = torch.ones_like(depth, dtype=torch.bool)
        valid = mask & (depth > 0)
        return torch.where(mask & ~valid, masked_mean(depth, valid), depth)

    def refined_terms(self, x: torch.Tensor, full: torch.Tensor, head: bool = True,
                      region: torch.Tensor | None = None, window: torch.Tensor | None = None,
                      coarse: tuple[torch.Tensor, torch.Tensor] | None = None) -> dict[str, torch.Tensor]:
        """The (B,1,H',W') terms of a refined model's depth, in the network's unit: `base` (the
        coarse base, `residual_base`, upsampled within the mask) and `REFINED_PARTS`: the
        network's `correction` upsampled so, the fine `band` (the full-size LQ depth less that
        base) soft-thresholded, and (where `head`) the `head`'s correction (which reads the coarse
        correction as an input: its loss does not train the coarse network), computed only
        around `region` (B,1,H',W') bool where one is given (`RefineHead.within`). `full` is the
        whole frame, or its `window` (4,) int64 (top, left, frame height, frame width) of
        `full`'s size: the terms there are the whole frame's, and the head's too at the pixels
        `REACH_PX` or more inside the window's sides that are not the frame's. `coarse`: `coarse(x)`
        when it has been computed already."""
        unit = BAND_UNIT_MM / self.depth_scale_mm
        small_mask = x[:, MASK_CHANNEL:MASK_CHANNEL + 1] if self.mask_channel else torch.ones_like(x[:, :1])
        full_mask = full[:, MASK_CHANNEL:MASK_CHANNEL + 1] if self.mask_channel else torch.ones_like(full[:, :1])
        base, correction = self.coarse(x) if coarse is None else coarse
        objects_mean = masked_mean(base, small_mask)
        size = (full.shape[-2], full.shape[-1])
        base = masked_upsample(base, small_mask, size, objects_mean, window)
        correction = masked_upsample(correction, small_mask, size, torch.zeros_like(objects_mean), window)
        depth = full[:, DEPTH_CHANNEL:DEPTH_CHANNEL + 1]
        valid = (depth > 0).to(depth.dtype)
        band = (depth - base) * valid
        shrunk = soft_threshold(band, self.detail_threshold_mm / self.depth_scale_mm)
        terms = {"base": base, "correction": correction, "band": shrunk}
        if head:
            features = [full[:, :3], full_mask, valid, band / unit, shrunk / unit, correction.detach() / unit]
            features = torch.cat(features, dim=1)
            terms["head"] = (self.head(features) if region is None else self.head.within(features, region)) * unit
        return terms

    def refined(self, x: torch.Tensor, full: torch.Tensor, parts: tuple[str, ...] = REFINED_PARTS,
                window: torch.Tensor | None = None,
                coarse: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor:
        """(B,1,H',W') mm: the coarse base plus the `parts` of `refined_terms` (of the whole frame
        or of its `window`; from `coarse` terms computed already)."""
        terms = self.refined_terms(x, full, head="head" in parts, window=window, coarse=coarse)
        return self.output(terms["base"] + sum(terms[part] for part in parts))

    def output(self, depth: torch.Tensor) -> torch.Tensor:
        """Depth in the network's unit → mm, clamped at 0 with `relu_output`."""
        depth = depth * self.depth_scale_mm
        return F.relu(depth) if self.relu_output else depth


def load_network(path: Path) -> tuple[DenoiseNetwork, dict[str, Any]]:
    """The trained network of a training checkpoint (Lightning's file, read by torch alone) in
    eval mode, and the hyperparameters it was trained with (`ARCHITECTURE`'s value where an older
    checkpoint lacks one); a clear error when it is not one of ours."""
    if not Path(path).is_file():
        raise StageInputError(f"{path}: no checkpoint here", "train")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
        hyperparameters = {**ARCHITECTURE, **checkpoint["hyper_parameters"]}
        weights = {key.removeprefix(CHECKPOINT_PREFIX): value for key, value in checkpoint["state_dict"].items()}
        network = DenoiseNetwork(**{key: hyperparameters[key] for key in ARCHITECTURE})
        network.load_state_dict(weights)
    except pickle.UnpicklingError:
        raise InputError(f"{path}: torch refuses to load it (it holds objects other than weights and settings: "
                         "not a checkpoint of depth_denoise, or not a safe one)") from None
    except (RuntimeError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as error:
        raise InputError(f"{path}: not a depth_denoise checkpoint of this architecture ({error})") from None
    return network.eval(), hyperparameters
