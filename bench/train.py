"""Benchmark of training: throughput, and residual against absolute depth prediction.

1. Throughput: training samples per second on full-size 1920x1080 frames, each model at its own
   image scale (conf/base's 0.25 with its refinement head, the paper's 0.5 with 32 channels), on
   this machine's CPU (and GPU when there is one).
2. Residual vs absolute: both trained the same way on the data that `kedro run` left in data/
   (run it first); each one's validation L1, which chooses (the test split is never looked at).
3. Seeds: conf/base trained with seeds 0, 1, 2 on that data: the spread training adds.
4. Loader: the training data loader alone at the paper's scale (full-size simulated frames,
   960x540 samples), samples/s with 0, 1 and 2 worker processes, from the augmented store and
   drawn online (train.online_augmentation): what a GPU would be fed (its own figure needs a GPU).
Usage: python bench/train.py [throughput|compare|seeds|loader|all]
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
import warnings
from dataclasses import replace
from pathlib import Path

import torch
from omegaconf import OmegaConf
from torch.utils.data import DataLoader

from common import Record, mask_channel, parameters
from depth_denoise.augmentation import Augmenter, AugmentParams, augment_store
from depth_denoise.frames import Frame, FrameStore, FrameStream, write_frame_store
from depth_denoise.frames.align import Alignment
from depth_denoise.model.data import AugmentingDataset, FrameDataset
from depth_denoise.model.inputs import input_channels
from depth_denoise.model.module import DenoiseModule
from depth_denoise.model.params import TrainParams
from depth_denoise.model.training import train
from depth_denoise.parallel import Parallel
from depth_denoise.rig.simulated import SimulatedRig

ROOT = Path(__file__).resolve().parents[1]




def throughput(record: Record) -> None:
    """Training steps (`DenoiseModule.training_step`, as Lightning runs them) of conf/base's model
    and the paper's on random full-size 1920x1080 frames, each at its own image scale; a
    refinement head learns on the loss region's box, here a centred one of 14 % of the frame
    (the median head window of bench/predict.py's frames)."""
    base = parameters("train")
    device = "cuda" if torch.cuda.is_available() else "cpu"
    name = torch.cuda.get_device_name() if device == "cuda" else f"CPU, {torch.get_num_threads()} threads"
    height, width = 1080, 1920
    for label, section in (("conf/base", base), ("paper", parameters("train", "paper"))):
        model_params, channel = section["model"], mask_channel(section)
        model = DenoiseModule(**model_params, mask_channel=channel).to(device)
        optimizer = model.configure_optimizers()["optimizer"]
        batch, scale = base["batch_size"], section["image_scale"]
        size = (round(height * scale), round(width * scale))
        inputs = {"input": torch.rand(batch, input_channels(model_params["valid_channel"], channel), *size,
                                      device=device)}
        if model.network.refines:
            inputs["full"] = torch.rand(batch, input_channels(False, channel), height, width, device=device)
            size = (height, width)
        inputs["target"] = torch.rand(batch, 1, *size, device=device) * 1000
        inputs["mask"] = torch.zeros_like(inputs["target"], dtype=torch.bool)
        top, left = round(0.31 * size[0]), round(0.31 * size[1])
        inputs["mask"][..., top:size[0] - top, left:size[1] - left] = True
        scaler = torch.amp.GradScaler(enabled=device == "cuda")
        steps, start = 0, None
        for step in range(6 if device == "cpu" else 30):
            if step == 1:
                start = time.perf_counter()  # the first step warms up
            with torch.autocast(device, enabled=device == "cuda"), warnings.catch_warnings():
                warnings.simplefilter("ignore")  # self.log without a Trainer
                loss = model.training_step(inputs, step)
            optimizer.zero_grad()
            scaler.scale(loss).backward()
            scaler.step(optimizer)
            scaler.update()
            steps += step >= 1
        if device == "cuda":
            torch.cuda.synchronize()
        rate = steps * batch / (time.perf_counter() - start)
        head = f", a {model_params['refine_channels']}-channel head" if model.network.refines else ""
        record.add(f"training, {label} model ({model_params['channels']} channels{head}), image scale {scale} of a "
                   f"1920x1080 frame, batch {batch}, {name}", rate, "samples/s")


def trained(changes: dict) -> dict:
    """The summary of conf/base's training with `changes`, on the data of the last `kedro run`."""
    split = json.loads((ROOT / "data" / "05_model_input" / "split.json").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        params = TrainParams.from_params(OmegaConf.to_container(OmegaConf.merge(parameters("train"), changes)))
        return train(FrameStore(ROOT / "data" / "04_augmented" / "frames.zarr"),
                     FrameStore(ROOT / "data" / "03_masked" / "frames.zarr"), split, params, Path(tmp)).summary


def compare(record: Record) -> None:
    """Residual vs absolute depth, chosen on the validation split (the test split is not looked at)."""
    for residual in (True, False):
        summary = trained({"model": {"residual": residual}})
        what = "residual" if residual else "absolute"
        record.add(f"{what} depth: validation L1 (the training's val/l1_mm)", summary["val_l1_mm"],
                   "mm")
        record.add(f"{what} depth: best validation loss", summary["best_val_loss"], "mm")


def seeds(record: Record) -> None:
    """conf/base trained with three seeds: the spread that training alone adds to the figures."""
    runs = [trained({"seed": seed}) for seed in (0, 1, 2)]
    for seed, summary in enumerate(runs):
        for key in ("val_l1_mm", "test_l1_mm", "test_input_l1_mm"):
            record.add(f"seed {seed}: {key}", summary[key], "mm")
    for key in ("val_l1_mm", "test_l1_mm"):
        values = [summary[key] for summary in runs]
        record.add(f"{key}: spread over 3 seeds (max − min)", max(values) - min(values), "mm")


def paper_scale_stores(folder: Path, frames: int, scale: float = 0.5, split: dict | None = None,
                       ) -> tuple[FrameStore, FrameStore, list[str], tuple[int, int]]:
    """A masked store of `frames` full-size simulated pairs (the true object mask standing in for
    the mask stage's) and its augmented store at `scale` (4 augmentations of each training pair)
    in `folder`; their frame ids and the samples' (h,w)."""
    rig = SimulatedRig.from_params({**parameters("simulate"), "resolution_scale": 1.0}, parameters("rig"))
    alignment = Alignment(lq=rig.lq, hq=rig.hq, T_lq_from_hq=rig.T_lq_from_hq)

    def masked(index: int) -> Frame:
        frame = alignment.align(rig.render(index))
        return replace(frame, mask=rig.ground_truth(index)["mask"])

    ids = [f"{index:05d}" for index in range(frames)]
    augment = AugmentParams.from_params({**parameters("dataset")["augment"], "num_augmentations": 4})
    masked_path, augmented_path = folder / "masked.zarr", folder / "augmented.zarr"
    write_frame_store(masked_path, FrameStream(ids, rig.lq, rig.T_lq_from_hq, map(masked, range(frames)),
                                               with_mask=True))
    store = FrameStore(masked_path)
    split = {**(split or {"train": ids}), "masked_store": store.store_id}
    write_frame_store(augmented_path, augment_store(store, split, augment, scale, False, Parallel(1)))
    return store, FrameStore(augmented_path), ids, rig.lq.scaled(scale).shape


def loader(record: Record, frames: int = 8, batches: int = 6) -> None:
    """The training data loader alone at the paper's scale (960x540 samples of full-size frames):
    from the augmented store, written at that scale, and drawn online from the masked store."""
    model, scale = parameters("train")["model"], 0.5
    augment = AugmentParams.from_params({**parameters("dataset")["augment"], "num_augmentations": 4})
    with tempfile.TemporaryDirectory() as tmp:
        store, stored, ids, shape = paper_scale_stores(Path(tmp), frames, scale)
        datasets = {
            "stored (04_augmented)": FrameDataset(stored, stored.frame_ids, shape, model["depth_scale_mm"],
                                                  model["valid_channel"]),
            "online (train.online_augmentation)": AugmentingDataset(Augmenter(store, augment, scale), ids, shape,
                                                                    model["depth_scale_mm"], model["valid_channel"]),
        }
        camera = store.lq_camera
        for name, dataset in datasets.items():
            for workers in (0, 1, 2):
                record.add(f"the loader alone, {name}, {camera.width}x{camera.height} frames → {shape[1]}x{shape[0]} "
                           f"samples, {workers} worker process(es)", _samples_per_s(dataset, workers, batches),
                           "samples/s")


def _samples_per_s(dataset: FrameDataset, workers: int, batches: int) -> float:
    """Samples per second that a shuffled loader of `workers` processes gives, batches of 4, once started."""
    batches_read, start = 0, None
    data = DataLoader(dataset, batch_size=4, shuffle=True, num_workers=workers, persistent_workers=workers > 0,
                      generator=torch.Generator().manual_seed(0))
    while batches_read < batches:
        for _ in data:
            if start is None:
                start = time.perf_counter()  # the first batch starts the workers
            else:
                batches_read += 1
            if batches_read == batches:
                break
    return batches * 4 / (time.perf_counter() - start)


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "all"
    for name, bench in (("throughput", throughput), ("compare", compare), ("seeds", seeds), ("loader", loader)):
        if what in (name, "all"):
            record = Record(f"train_{name}")
            bench(record)
            record.save()
