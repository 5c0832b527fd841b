"""The UNet of the paper: 4 down / 4 up levels of double convolutions, with extra skip
connections in the downward path (the input, average-pooled, joins every encoder level)."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def double_conv(inputs: int, outputs: int) -> nn.Sequential:
    """(conv 3x3, batch norm, ReLU) x 2."""
    return nn.Sequential(
        nn.Conv2d(inputs, outputs, 3, padding=1, bias=False), nn.BatchNorm2d(outputs), nn.ReLU(inplace=True),
        nn.Conv2d(outputs, outputs, 3, padding=1, bias=False), nn.BatchNorm2d(outputs), nn.ReLU(inplace=True),
    )


class UNet(nn.Module):
    """(B, in_channels, H, W) → (B, 1, H, W), any H and W (padded to a multiple of 16 inside).

    channels: feature maps at the first level (doubling per level); bilinear: upsample by
    interpolation (else transposed convolutions); input_skips: concatenate the pooled input at
    every encoder level. The output is linear: the Lightning module applies the output activation.
    """

    LEVELS = 4

    def __init__(self, in_channels: int = 5, channels: int = 32, bilinear: bool = True,
                 input_skips: bool = True) -> None:
        super().__init__()
        self.input_skips = input_skips
        widths = [channels * 2**level for level in range(self.LEVELS + 1)]
        extra = in_channels if input_skips else 0
        self.inc = double_conv(in_channels, widths[0])
        self.down = nn.ModuleList(double_conv(widths[k] + extra, widths[k + 1]) for k in range(self.LEVELS))
        self.up = nn.ModuleList()
        self.up_conv = nn.ModuleList()
        for k in reversed(range(self.LEVELS)):
            if bilinear:
                self.up.append(nn.Sequential(nn.Upsample(scale_factor=2, mode="bilinear", align_corners=False),
                                             nn.Conv2d(widths[k + 1], widths[k], 1)))
            else:
                self.up.append(nn.ConvTranspose2d(widths[k + 1], widths[k], 2, stride=2))
            self.up_conv.append(double_conv(2 * widths[k], widths[k]))
        self.out = nn.Conv2d(widths[0], 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        height, width = x.shape[-2:]
        multiple = 2**self.LEVELS
        x = F.pad(x, (0, -width % multiple, 0, -height % multiple))
        features = [self.inc(x)]
        pooled = x
        for down in self.down:
            h = F.max_pool2d(features[-1], 2)
            if self.input_skips:
                pooled = F.avg_pool2d(pooled, 2)
                h = torch.cat([h, pooled], dim=1)
            features.append(down(h))
        h = features.pop()
        for up, conv in zip(self.up, self.up_conv, strict=True):
            h = conv(torch.cat([features.pop(), up(h)], dim=1))
        return self.out(h)[..., :height, :width]
