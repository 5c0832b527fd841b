"""The `train` parameters (conf/base/parameters_train.yml) as typed sections."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

from depth_denoise.errors import InputError
from depth_denoise.params import Section, number


@dataclass(frozen=True)
class ModelParams(Section):
    """`train.model`: the arguments of `DenoiseModule` (the network and its optimisation)."""

    SECTION = "train.model"

    channels: int = number(minimum=1)
    bilinear: bool
    input_skips: bool
    relu_output: bool
    valid_channel: bool
    residual: bool
    loss: Literal["l1", "l2", "huber"]
    optimizer: Literal["rmsprop", "adam"]
    learning_rate: float = number(above=0)
    lr_patience: int = number(minimum=0)
    depth_scale_mm: float = number(above=0)
    refine_channels: int = number(minimum=0)  # the refinement head's width at the camera's resolution; 0: none
    refine_loss: Literal["l1", "l2", "huber"]  # the head's loss, on top of the coarse chain's `loss`
    max_correction_mm: float | None = number(None, above=0)  # the correction saturates at this; None: unbounded
    color_jitter: float = number(0.0, minimum=0, maximum=1)  # training: RGB channels permuted, gains in 1 ± this

    def __post_init__(self) -> None:
        if self.refine_channels and not self.residual:
            raise InputError(f"parameter {self.SECTION}.refine_channels {self.refine_channels} needs "
                             f"{self.SECTION}.residual true (the head refines a correction of the LQ depth)")
        if self.max_correction_mm is not None and not self.residual:
            raise InputError(f"parameter {self.SECTION}.max_correction_mm {self.max_correction_mm} needs "
                             f"{self.SECTION}.residual true (it bounds a correction of the LQ depth)")

    def arguments(self) -> dict[str, Any]:
        """The keyword arguments of `DenoiseModule`."""
        return asdict(self)


@dataclass(frozen=True)
class TrainParams(Section):
    """`train`: the run (seed, epochs), the data loading and the input's scale, and the model."""

    SECTION = "train"

    seed: int
    max_epochs: int = number(minimum=1)
    batch_size: int = number(minimum=1)
    loader_workers: int = number(minimum=0)
    image_scale: float = number(above=0, maximum=1)
    online_augmentation: bool  # the K motions drawn in the loader's workers, not read from 04_augmented
    # the mask channel: hq (the paper's HQ-derived mask), lq (the LQ-only mask) or none
    input_mask: Literal["hq", "lq", "none"]
    # the loss region: paper (the HQ-derived mask after its LQ refinement) or trusted (before it,
    # less the aligned HQ's unreliable pixels: `geometry.trusted_region`)
    loss_region: Literal["paper", "trusted"]
    # the soft threshold of the LQ depth's fine band at inference (`Denoiser`)
    detail_threshold_mm: float = number(minimum=0)
    model: ModelParams
    devices: int = number(minimum=1)  # processes (GPUs, or CPU processes without one) per node
    num_nodes: int = number(minimum=1)
    strategy: Literal["auto", "ddp"]
    precision: Literal["32", 32, "bf16-mixed", "16-mixed"]  # 32 as YAML's string or --params' number
    launcher: Literal["torchrun", "srun"]  # how several processes start: torchrun (one node) | srun (SLURM)

    @property
    def store_scale(self) -> float:
        """The scale of the training frames (the augment stage's): the camera's own for a model
        with a refinement head (it trains at full size), else `image_scale`."""
        return 1.0 if self.model.refine_channels else self.image_scale

    @property
    def mask_channel(self) -> bool:
        """Whether the network takes a mask channel (`input_mask` hq or lq)."""
        return self.input_mask != "none"

    @property
    def processes(self) -> int:
        """Training processes in all: devices × nodes."""
        return self.devices * self.num_nodes

    def __post_init__(self) -> None:
        if self.processes > 1 and self.strategy != "ddp":
            raise InputError(f"parameter train.strategy must be ddp for {self.processes} processes (train.devices × "
                             f"train.num_nodes), got {self.strategy!r}")
        if self.launcher == "torchrun" and self.num_nodes > 1:
            raise InputError("parameter train.launcher torchrun starts one node's processes: use srun (SLURM) for "
                             f"train.num_nodes = {self.num_nodes}")
