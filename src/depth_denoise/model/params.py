"""The `train` parameters (conf/base/parameters_train.yml) as typed sections."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from depth_denoise.params import parse_params


@dataclass(frozen=True)
class ModelParams:
    """`train.model`: the arguments of `DenoiseModule` (the network and its optimisation)."""

    channels: int
    bilinear: bool
    input_skips: bool
    relu_output: bool
    valid_channel: bool
    residual: bool
    loss: str
    optimizer: str
    learning_rate: float
    lr_patience: int
    depth_scale_mm: float

    def arguments(self) -> dict[str, Any]:
        """The keyword arguments of `DenoiseModule`."""
        return asdict(self)


@dataclass(frozen=True)
class TrainParams:
    """`train`: the run (seed, epochs), the data loading and the input's scale, and the model."""

    seed: int
    max_epochs: int
    batch_size: int
    loader_workers: int
    image_scale: float
    model: ModelParams

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> TrainParams:
        """From `train`; raises naming a missing or unknown parameter."""
        return parse_params(cls, params, "train")
