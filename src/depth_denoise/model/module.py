"""The LightningModule: training logic only; the network is `UNet`."""

from __future__ import annotations

import pickle
import zipfile
from pathlib import Path
from typing import Any

import pytorch_lightning as pl
import torch
import torch.nn.functional as F

from depth_denoise.errors import InputError, StageInputError
from depth_denoise.model.inputs import DEPTH_CHANNEL, MASK_CHANNEL, input_channels
from depth_denoise.model.losses import masked_loss
from depth_denoise.model.refine import BAND_UNIT_MM, RefineHead, masked_mean, masked_upsample, soft_threshold
from depth_denoise.model.unet import UNet

OPTIMIZERS = ("rmsprop", "adam")
#: what a refined model adds to the coarse base (`DenoiseModule.refined`); the ablations leave parts out
REFINED_PARTS = ("correction", "band", "head")


class DenoiseModule(pl.LightningModule):
    """(LQ RGB-D + mask) → denoised depth in mm. `residual`: the network predicts a correction
    added to the LQ depth instead of the depth itself; `relu_output`: depth is clamped at 0.
    `refine_channels` > 0 (a residual model): a `RefineHead` of that width at the camera's
    resolution, with the fine band soft-thresholded by `detail_threshold_mm` as its start, trained
    by `refine_loss` on top of the coarse chain (which `loss` trains)."""

    def __init__(self, channels: int = 32, bilinear: bool = True, input_skips: bool = True, relu_output: bool = True,
                 valid_channel: bool = False, residual: bool = True, loss: str = "l1", optimizer: str = "rmsprop",
                 learning_rate: float = 1e-3, lr_patience: int = 5, depth_scale_mm: float = 1000.0,
                 mask_channel: bool = True, refine_channels: int = 0, refine_loss: str = "l2",
                 detail_threshold_mm: float = 0.0) -> None:
        super().__init__()
        self.save_hyperparameters()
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

    def forward(self, x: torch.Tensor, full: torch.Tensor | None = None) -> torch.Tensor:
        """x (B,C,h,w) from `network_input` at the network's scale → depth (B,1,h,w) mm; a refined
        model also takes `full` (B,C',H,W), `network_input` at the camera's size without the valid
        channel, and gives (B,1,H,W) mm (`refined`)."""
        if self.refines:
            if full is None:
                raise InputError("this model has a refinement head (train.model.refine_channels): give it the "
                                 "full-size input as well")
            return self.refined(x, full)
        depth = self.net(x) * self.hparams.depth_scale_mm
        if self.hparams.residual:
            depth = depth + self.residual_base(x) * self.hparams.depth_scale_mm
        return F.relu(depth) if self.hparams.relu_output else depth

    def residual_base(self, x: torch.Tensor) -> torch.Tensor:
        """(B,1,H,W): the LQ depth channel, its holes inside the mask filled with the mean LQ
        depth of the image's objects (what the correction starts from)."""
        depth = x[:, DEPTH_CHANNEL:DEPTH_CHANNEL + 1]
        if self.hparams.mask_channel:
            mask = x[:, MASK_CHANNEL:MASK_CHANNEL + 1] > 0
        else:
            mask = torch.ones_like(depth, dtype=torch.bool)
        valid = mask & (depth > 0)
        return torch.where(mask & ~valid, masked_mean(depth, valid), depth)

    def refined_terms(self, x: torch.Tensor, full: torch.Tensor, head: bool = True) -> dict[str, torch.Tensor]:
        """The (B,1,H,W) terms of a refined model's depth, in the network's unit: `base` (the
        coarse base, `residual_base`, upsampled within the mask) and `REFINED_PARTS`: the
        network's `correction` upsampled so, the fine `band` (the full-size LQ depth less that
        base) soft-thresholded, and (where `head`) the `head`'s correction (which reads the coarse
        correction as an input: its loss does not train the coarse network)."""
        hparams = self.hparams
        unit = BAND_UNIT_MM / hparams.depth_scale_mm
        ones = torch.ones_like(x[:, :1])
        small_mask = x[:, MASK_CHANNEL:MASK_CHANNEL + 1] if hparams.mask_channel else ones
        full_mask = full[:, MASK_CHANNEL:MASK_CHANNEL + 1] if hparams.mask_channel else torch.ones_like(full[:, :1])
        base = self.residual_base(x)
        size = (full.shape[-2], full.shape[-1])
        objects_mean = masked_mean(base, small_mask)
        base = masked_upsample(base, small_mask, size, objects_mean)
        correction = masked_upsample(self.net(x), small_mask, size, torch.zeros_like(objects_mean))
        depth = full[:, DEPTH_CHANNEL:DEPTH_CHANNEL + 1]
        valid = (depth > 0).to(depth.dtype)
        band = (depth - base) * valid
        shrunk = soft_threshold(band, hparams.detail_threshold_mm / hparams.depth_scale_mm)
        terms = {"base": base, "correction": correction, "band": shrunk}
        if head:
            features = [full[:, :3], full_mask, valid, band / unit, shrunk / unit, correction.detach() / unit]
            terms["head"] = self.head(torch.cat(features, dim=1)) * unit
        return terms

    def refined(self, x: torch.Tensor, full: torch.Tensor, parts: tuple[str, ...] = REFINED_PARTS) -> torch.Tensor:
        """(B,1,H,W) mm: the coarse base plus the `parts` of `refined_terms`."""
        terms = self.refined_terms(x, full, head="head" in parts)
        return self._output(terms["base"] + sum(terms[part] for part in parts))

    def _output(self, depth: torch.Tensor) -> torch.Tensor:
        """Depth in the network's unit → mm, clamped at 0 with `relu_output`."""
        depth = depth * self.hparams.depth_scale_mm
        return F.relu(depth) if self.hparams.relu_output else depth

    def _step(self, batch: dict[str, torch.Tensor], stage: str) -> torch.Tensor:
        target, mask = batch["target"], batch["mask"]
        if self.refines:  # the coarse chain learns by `loss`, the head on top of it by `refine_loss`
            terms = self.refined_terms(batch["input"], batch["full"])
            coarse = terms["base"] + terms["correction"] + terms["band"]
            prediction = self._output(coarse.detach() + terms["head"])
            loss = masked_loss(self._output(coarse), target, mask, self.hparams.loss) \
                + masked_loss(prediction, target, mask, self.hparams.refine_loss)
        else:
            prediction = self(batch["input"])
            loss = masked_loss(prediction, target, mask, self.hparams.loss)
        size = batch["input"].shape[0]
        self.log(f"{stage}/loss", loss, prog_bar=True, on_epoch=True, on_step=stage == "train", batch_size=size,
                 sync_dist=stage != "train")  # over every process's share of the frames under DDP
        if stage != "train":  # L1 where the input has depth too, as the input's own error is measured
            compared = batch["mask"] & batch["lq_depth"].isfinite()
            self.log(f"{stage}/l1_mm", masked_loss(prediction, batch["target"], compared, "l1"), batch_size=size,
                     sync_dist=True)
            self.log(f"{stage}/input_l1_mm", masked_loss(batch["lq_depth"].nan_to_num(), batch["target"], compared,
                                                         "l1"), batch_size=size, sync_dist=True)
        return loss

    def training_step(self, batch: dict[str, torch.Tensor], batch_index: int) -> torch.Tensor:
        return self._step(batch, "train")

    def validation_step(self, batch: dict[str, torch.Tensor], batch_index: int) -> None:
        self._step(batch, "val")

    def test_step(self, batch: dict[str, torch.Tensor], batch_index: int) -> None:
        self._step(batch, "test")

    def configure_optimizers(self) -> dict[str, Any]:
        hparams = self.hparams
        if hparams.optimizer == "rmsprop":
            optimizer = torch.optim.RMSprop(self.parameters(), lr=hparams.learning_rate, momentum=0.9,
                                            weight_decay=1e-8)
        elif hparams.optimizer == "adam":
            optimizer = torch.optim.Adam(self.parameters(), lr=hparams.learning_rate)
        else:
            raise InputError(f"optimizer must be one of {OPTIMIZERS}, got {hparams.optimizer!r}")
        scheduler = torch.optim.lr_scheduler.ReduceLROnPlateau(optimizer, patience=hparams.lr_patience)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "monitor": "val/loss"}}


def load_model(path: Path) -> DenoiseModule:
    """A trained module from a checkpoint, or a clear error when it is not one of ours."""
    if not Path(path).is_file():
        raise StageInputError(f"{path}: no checkpoint here", "train")
    try:
        return DenoiseModule.load_from_checkpoint(path, map_location="cpu")
    except pickle.UnpicklingError:
        raise InputError(f"{path}: torch refuses to load it (it holds objects other than weights and settings: "
                         "not a checkpoint of depth_denoise, or not a safe one)") from None
    except (RuntimeError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as error:
        raise InputError(f"{path}: not a depth_denoise checkpoint of this architecture ({error})") from None
