"""Benchmark of training: throughput, and residual against absolute depth prediction.

1. Throughput: training samples per second at image scale 0.5 of full-size frames (960x540
   network input) for conf/base's model and the paper's (32 channels), on this machine's CPU
   (and GPU when there is one).
2. Residual vs absolute: both trained the same way on the data that `kedro run` left in data/
   (run it first); each one's validation L1, which chooses (the test split is never looked at).
3. Seeds: conf/base trained with seeds 0, 1, 2 on that data: the spread training adds.
Usage: python bench/train.py [throughput|compare|seeds|all]
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import torch

from common import parameters
from depth_denoise.frames import FrameStore
from depth_denoise.model.module import DenoiseModule
from depth_denoise.model.params import TrainParams
from depth_denoise.model.training import train

ROOT = Path(__file__).resolve().parents[1]




def merged(base: dict, override: dict) -> dict:
    return {k: merged(base[k], override[k]) if isinstance(base.get(k), dict) and k in override
            else override.get(k, base[k]) for k in base} | {k: v for k, v in override.items() if k not in base}


def throughput() -> None:
    base = parameters("train")
    device = "cuda" if torch.cuda.is_available() else "cpu"
    name = torch.cuda.get_device_name() if device == "cuda" else f"CPU, {torch.get_num_threads()} threads"
    paper = merged(base, parameters("train", "paper"))["model"]
    for label, model_params in (("conf/base", base["model"]), ("paper", paper)):
        model = DenoiseModule(**model_params).to(device)
        optimizer = model.configure_optimizers()["optimizer"]
        batch = base["batch_size"]
        x = torch.rand(batch, 5, 540, 960, device=device)
        target = torch.rand(batch, 1, 540, 960, device=device) * 1000
        mask = torch.ones_like(target, dtype=torch.bool)
        scaler = torch.amp.GradScaler(enabled=device == "cuda")
        steps, start = 0, None
        for step in range(6 if device == "cpu" else 30):
            if step == 1:
                start = time.perf_counter()  # the first step warms up
            with torch.autocast(device, enabled=device == "cuda"):
                loss = ((model(x) - target).abs() * mask).mean()
            optimizer.zero_grad()
            scaler.scale(loss).backward()
            scaler.step(optimizer)
            scaler.update()
            steps += step >= 1
        if device == "cuda":
            torch.cuda.synchronize()
        rate = steps * batch / (time.perf_counter() - start)
        print(f"training throughput, {label} model ({model_params['channels']} channels), 960x540 input, "
              f"batch {batch}, {name}: {rate:.2f} samples/s")


def trained(changes: dict) -> dict:
    """The summary of conf/base's training with `changes`, on the data of the last `kedro run`."""
    split = json.loads((ROOT / "data" / "05_model_input" / "split.json").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        return train(FrameStore(ROOT / "data" / "04_augmented" / "frames.zarr"),
                     FrameStore(ROOT / "data" / "03_masked" / "frames.zarr"), split,
                     TrainParams.from_params(merged(parameters("train"), changes)), Path(tmp)).summary


def compare() -> None:
    """Residual vs absolute depth, chosen on the validation split (the test split is not looked at)."""
    for residual in (True, False):
        summary = trained({"model": {"residual": residual}})
        print(f"{'residual' if residual else 'absolute'} depth: validation L1 {summary['val_l1_mm']:.2f} mm, "
              f"best val loss {summary['best_val_loss']:.2f}")


def seeds() -> None:
    """conf/base trained with three seeds: the spread that training alone adds to the figures."""
    runs = [trained({"seed": seed}) for seed in (0, 1, 2)]
    for seed, summary in enumerate(runs):
        print(f"seed {seed}: validation L1 {summary['val_l1_mm']:.2f} mm, test L1 {summary['test_l1_mm']:.2f} mm "
              f"(input {summary['test_input_l1_mm']:.2f} mm)")
    for key in ("val_l1_mm", "test_l1_mm"):
        values = [summary[key] for summary in runs]
        print(f"{key}: {min(values):.2f}-{max(values):.2f} mm over 3 seeds (spread {max(values) - min(values):.2f})")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "all"
    if what in ("throughput", "all"):
        throughput()
    if what in ("compare", "all"):
        compare()
    if what in ("seeds", "all"):
        seeds()
