"""The `train` parameters (conf/base/parameters_train.yml) as typed sections."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from depth_denoise.errors import InputError
from depth_denoise.geometry import check_image_scale
from depth_denoise.model.inputs import INPUT_MASKS
from depth_denoise.params import check_choice, check_non_negative, parse_params

STRATEGIES = ("auto", "ddp")
PRECISIONS = ("32", "bf16-mixed", "16-mixed")
LAUNCHERS = ("torchrun", "srun")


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
    online_augmentation: bool  # the K motions drawn in the loader's workers, not read from 04_augmented
    input_mask: str  # the mask channel: hq (the paper's HQ-derived mask), lq (the LQ-only mask) or none
    detail_threshold_mm: float  # the soft threshold of the LQ depth's fine band at inference (`Denoiser`)
    model: ModelParams
    devices: int  # processes (GPUs, or CPU processes without one) per node
    num_nodes: int
    strategy: str  # auto | ddp
    precision: str  # 32 | bf16-mixed | 16-mixed
    launcher: str  # how several processes start: torchrun (one node) | srun (SLURM)

    @property
    def processes(self) -> int:
        """Training processes in all: devices × nodes."""
        return self.devices * self.num_nodes

    def __post_init__(self) -> None:
        for key, least in (("max_epochs", 1), ("batch_size", 1), ("loader_workers", 0)):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise InputError(f"parameter train.{key} must be an integer >= {least}, got {value!r}")
        check_choice(self.input_mask, INPUT_MASKS, "train.input_mask")
        check_choice(self.strategy, STRATEGIES, "train.strategy")
        check_choice(str(self.precision), PRECISIONS, "train.precision")
        check_choice(self.launcher, LAUNCHERS, "train.launcher")
        for key in ("devices", "num_nodes"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"parameter train.{key} must be an integer >= 1, got {value!r}")
        if self.processes > 1 and self.strategy != "ddp":
            raise InputError(f"parameter train.strategy must be ddp for {self.processes} processes (train.devices × "
                             f"train.num_nodes), got {self.strategy!r}")
        if self.launcher == "torchrun" and self.num_nodes > 1:
            raise InputError("parameter train.launcher torchrun starts one node's processes: use srun (SLURM) for "
                             f"train.num_nodes = {self.num_nodes}")
        check_image_scale(self.image_scale)
        check_non_negative(self.detail_threshold_mm, "train.detail_threshold_mm")

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> TrainParams:
        """From `train`; raises naming a missing or unknown parameter."""
        return parse_params(cls, params, "train")
