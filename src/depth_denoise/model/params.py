"""The `train` parameters (conf/base/parameters_train.yml) as typed sections."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from depth_denoise.errors import InputError
from depth_denoise.model.inputs import INPUT_MASKS
from depth_denoise.params import check_choice, parse_params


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
    input_mask: str  # the mask channel: hq (the paper's HQ-derived mask), lq (the LQ-only mask) or none
    model: ModelParams

    def __post_init__(self) -> None:
        for key, least in (("max_epochs", 1), ("batch_size", 1), ("loader_workers", 0)):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise InputError(f"parameter train.{key} must be an integer >= {least}, got {value!r}")
        check_choice(self.input_mask, INPUT_MASKS, "train.input_mask")
        if not 0 < self.image_scale <= 1:
            raise InputError(f"parameter train.image_scale must be in (0, 1], got {self.image_scale!r}")

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> TrainParams:
        """From `train`; raises naming a missing or unknown parameter."""
        return parse_params(cls, params, "train")
