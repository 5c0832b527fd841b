"""Benchmark of the augmentation of full-size pairs (1920x1080) at the paper's network scale (0.5:
960x540), one core.

Prints the milliseconds to prepare a source (read once for all its K augmentations) and the median
per augmented pair (both clouds and the mask moved and rendered), with conf/base's context and
with the whole frame (the paper's); then runs the augment stage (read, augment, compress, write
zarr) on one source with K = 4 and K = 12 in a fresh process and prints its throughput and peak
memory (it must not grow with K).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from common import Record, one_core, parameters, peak_memory_mb
from depth_denoise.augmentation import AugmentParams, augment_frame, prepare_source, sample_transform
from depth_denoise.frames import FrameStore, FrameStream, write_frame_store
from depth_denoise.pipelines.dataset.nodes import augment_frames

SCALE = parameters("train", "paper")["image_scale"]  # the augmented store is written at the network's scale


def stage(store: Path, k: int) -> None:
    """Child process: the augment stage with one worker."""
    one_core()
    augment = {**parameters("dataset")["augment"], "num_augmentations": k}
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        masked = FrameStore(store)
        split = {"train": masked.frame_ids, "masked_store": masked.store_id}
        train = {**parameters("train"), "image_scale": SCALE}
        write_frame_store(Path(tmp) / "a.zarr", augment_frames(masked, split, augment, train, 1, None))
        seconds = time.perf_counter() - start
    print(seconds, peak_memory_mb())


def main() -> None:
    from depth_denoise.frames.align import Alignment
    from depth_denoise.masking import MaskParams, object_mask
    from depth_denoise.rig.simulated import SimulatedRig

    rig = SimulatedRig.from_params({**parameters("simulate"), "resolution_scale": 1.0, "num_unseen_frames": 0},
                                   parameters("rig"))
    frame = Alignment(rig.lq, rig.hq, rig.T_lq_from_hq).align(rig.render(0))
    frame = frame.__class__(**{**frame.arrays(), "mask": object_mask(frame, rig.lq,
                                                                      MaskParams.from_params(parameters("dataset")["mask"]))})
    one_core()
    record = Record("augmentation")
    params = AugmentParams.from_params(parameters("dataset")["augment"])
    camera = rig.lq.scaled(SCALE)
    for context_px in (params.context_px, None):
        start = time.perf_counter()
        source = prepare_source(frame, rig.lq, SCALE, context_px)
        prepared = time.perf_counter() - start
        rng = np.random.default_rng(0)
        seconds = []
        for _ in range(10):
            T = sample_transform(rng, source.centre, params)
            start = time.perf_counter()
            augment_frame(source, T)
            seconds.append(time.perf_counter() - start)
        what = "whole frame" if context_px is None else f"context {context_px} px"
        where = f"a {rig.lq.width}x{rig.lq.height} pair at {camera.width}x{camera.height} ({what}), one core"
        record.add(f"{where}: source prepared", 1e3 * prepared, "ms")
        record.add(f"{where}: per augmented pair, median of 10 draws", 1e3 * np.median(seconds), "ms")
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "masked.zarr"
        write_frame_store(store, FrameStream(["00000"], rig.lq, rig.T_lq_from_hq, iter([frame]), with_mask=True))
        for k in (4, 12):
            result = subprocess.run([sys.executable, __file__, "--stage", str(store), str(k)], capture_output=True,
                                    text=True, check=True)
            total, peak = map(float, result.stdout.split()[-2:])
            stage = f"the augment stage, 1 source, K = {k} (read, augment, compress, write zarr)"
            record.add(f"{stage}: throughput", (k + 1) / total, "pairs/s")
            record.add(f"{stage}: peak memory", peak, "MB")
    record.save()


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--stage":
        stage(Path(sys.argv[2]), int(sys.argv[3]))
    else:
        main()
