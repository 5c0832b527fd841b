"""The figures a GPU gives (run by bench/gpu.sh, about 8 min on one GPU):

1. the paper's model (conf/paper: 32 channels at image scale 0.5, its batch size and loader
   workers) trained by the project's own `train` (Lightning, the loader as configured) on an
   augmented store of full-size simulated pairs at that scale, in 32-bit and bf16-mixed
   precision: training samples per second over the fit (validation included);
2. the conf/base deployed chain (`denoise_lq_frame`: the LQ-only mask, the network on the GPU,
   the upsampling and the fine band) on one 1280x720 and one 1920x1080 LQ frame: frames/s, the
   median of REPEATS runs.

Without CUDA it runs the same on the CPU (a check that the script works; its figures say CPU).
Usage: bash bench/gpu.sh [frames] [epochs]   (default 24 pairs, 3 epochs)
"""

from __future__ import annotations

import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import torch

from common import Record, median_ms, parameters, untrained_checkpoint
from depth_denoise.deploy import Denoiser, denoise_lq_frame
from depth_denoise.masking import LqMaskParams
from depth_denoise.model.params import TrainParams
from depth_denoise.model.training import train
from depth_denoise.rig.simulated import SimulatedRig
from train import paper_scale_stores

REPEATS = 20
PRECISIONS = ("32", "bf16-mixed")


def device_name() -> str:
    return torch.cuda.get_device_name() if torch.cuda.is_available() else f"CPU, {torch.get_num_threads()} threads"


def training(record: Record, frames: int, epochs: int) -> None:
    """The paper's model trained in each precision on the same store of `frames` pairs."""
    paper = TrainParams.from_params(parameters("train", "paper"))
    held_out = max(1, frames // 8)
    with tempfile.TemporaryDirectory() as tmp:
        ids = [f"{index:05d}" for index in range(frames)]
        split = {"train": ids[:-2 * held_out], "val": ids[-2 * held_out:-held_out], "test": ids[-held_out:]}
        masked, augmented, _, shape = paper_scale_stores(Path(tmp), frames, paper.image_scale, split)
        split["masked_store"] = masked.store_id
        for precision in PRECISIONS:
            params = replace(paper, max_epochs=epochs, precision=precision)
            models = Path(tmp) / precision
            models.mkdir()
            summary = train(augmented, masked, split, params, models).summary
            what = (f"training, the paper's model ({paper.model.channels} channels), {shape[1]}x{shape[0]} samples, "
                    f"batch {paper.batch_size}, {paper.loader_workers} loader workers, {precision}, {device_name()}")
            record.add(f"{what}: samples/s over the fit ({epochs} epoch(s) of {summary['train_samples']} samples, "
                       "validation included)", summary["samples_per_s"], "samples/s")


def chain(record: Record) -> None:
    """The conf/base deployed chain's frames/s at 1280x720 and 1920x1080, the network on the GPU."""
    base = parameters("train")
    lq_params = LqMaskParams.from_params(parameters("dataset")["lq_mask"])
    with tempfile.TemporaryDirectory() as tmp:
        denoiser = Denoiser(untrained_checkpoint(base, Path(tmp) / "model.ckpt"), base["image_scale"],
                            detail_threshold_mm=base["detail_threshold_mm"])
        denoiser.network.to("cuda" if torch.cuda.is_available() else "cpu")
        for scale in (2 / 3, 1.0):
            rig = SimulatedRig.from_params({**parameters("simulate"), "resolution_scale": scale, "num_frames": 1,
                                            "num_unseen_frames": 0}, parameters("rig"))
            pair = rig.render(0)

            def run(pair=pair, rig=rig) -> None:
                denoise_lq_frame(pair.lq_rgb, pair.lq_depth, rig.lq, denoiser, lq_params, "lq")
                if torch.cuda.is_available():
                    torch.cuda.synchronize()  # the GPU's work included

            rate = 1e3 / median_ms(run, REPEATS)
            record.add(f"the deployed chain (conf/base, {base['model']['channels']} channels at scale "
                       f"{base['image_scale']}), one {rig.lq.width}x{rig.lq.height} LQ frame, median of {REPEATS}, "
                       f"{device_name()}", rate, "frames/s")


def main(frames: int = 24, epochs: int = 3) -> None:
    record = Record("gpu")
    training(record, frames, epochs)
    chain(record)
    record.save()


if __name__ == "__main__":
    main(*(int(argument) for argument in sys.argv[1:3]))
