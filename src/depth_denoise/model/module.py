"""The LightningModule: training logic only; the network is `DenoiseNetwork`."""

from __future__ import annotations

from typing import Any

import pytorch_lightning as pl
import torch

from depth_denoise.errors import InputError
from depth_denoise.model.losses import masked_loss
from depth_denoise.model.network import ARCHITECTURE, DenoiseNetwork

OPTIMIZERS = ("rmsprop", "adam")


def jitter_colors(batch: dict[str, torch.Tensor], strength: float) -> dict[str, torch.Tensor]:
    """The batch's network inputs ("input" (B,C,h,w), and "full" (B,C',H,W) where there is one)
    with each sample's RGB channels (0-2, in [0, 1]) permuted at random and scaled by gains drawn
    from [1 - strength, 1 + strength], the same for both inputs of a sample: an object's label
    colours then do not tell the network which object, and so which material bias, it sees."""
    x = batch["input"]
    order = torch.rand(x.shape[0], 3, device=x.device).argsort(dim=1)
    gains = 1 + strength * (2 * torch.rand(x.shape[0], 3, 1, 1, device=x.device) - 1)
    jittered = {}
    for key in ("input", "full"):
        if key in batch:
            value = batch[key]
            index = order[:, :, None, None].expand(-1, -1, *value.shape[2:])
            rgb = (value[:, :3].gather(1, index) * gains).clamp(0, 1)
            jittered[key] = torch.cat([rgb, value[:, 3:]], dim=1)
    return jittered


class DenoiseModule(pl.LightningModule):
    """The training of a `DenoiseNetwork` (its arguments, and the optimisation's): `loss` trains
    the coarse chain and, with a refinement head (`refine_channels` > 0), `refine_loss` the head
    on top of it. Its checkpoint holds the network's weights under `network.` and every argument
    as hyperparameters: `load_network` reads it without Lightning."""

    def __init__(self, channels: int = ARCHITECTURE["channels"], bilinear: bool = ARCHITECTURE["bilinear"],
                 input_skips: bool = ARCHITECTURE["input_skips"], relu_output: bool = ARCHITECTURE["relu_output"],
                 valid_channel: bool = ARCHITECTURE["valid_channel"], residual: bool = ARCHITECTURE["residual"],
                 loss: str = "l1", optimizer: str = "rmsprop", learning_rate: float = 1e-3, lr_patience: int = 5,
                 depth_scale_mm: float = ARCHITECTURE["depth_scale_mm"],
                 mask_channel: bool = ARCHITECTURE["mask_channel"],
                 refine_channels: int = ARCHITECTURE["refine_channels"], refine_loss: str = "l2",
                 detail_threshold_mm: float = ARCHITECTURE["detail_threshold_mm"],
                 max_correction_mm: float | None = ARCHITECTURE["max_correction_mm"],
                 color_jitter: float = 0.0) -> None:
        """The network's arguments default to `ARCHITECTURE`'s values (what a checkpoint lacking
        one meant), in the order older checkpoints and model.json files list them."""
        super().__init__()
        self.save_hyperparameters()
        self.network = DenoiseNetwork(**{key: self.hparams[key] for key in ARCHITECTURE})

    def forward(self, x: torch.Tensor, full: torch.Tensor | None = None) -> torch.Tensor:
        """The network's depth (B,1,h,w) mm (a refined model's (B,1,H,W)): `DenoiseNetwork.forward`."""
        return self.network(x, full)

    def _step(self, batch: dict[str, torch.Tensor], stage: str) -> torch.Tensor:
        target, mask = batch["target"], batch["mask"]
        if stage == "train" and self.hparams.color_jitter:
            batch = batch | jitter_colors(batch, self.hparams.color_jitter)
        network = self.network
        if network.refines:  # the coarse chain learns by `loss`, the head on top of it by `refine_loss`
            terms = network.refined_terms(batch["input"], batch["full"], region=mask)  # the head where the loss reads
            coarse = terms["base"] + terms["correction"] + terms["band"]
            prediction = network.output(coarse.detach() + terms["head"])
            loss = masked_loss(network.output(coarse), target, mask, self.hparams.loss) \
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

