"""Benchmark of the align stage on full-size pairs (1920x1080 LQ, 1920x1200 HQ), one core.

Prints the median milliseconds per pair of the alignment itself and with the raw file read,
then runs the whole stage (read, align, write the zarr store) in a fresh process on 5 and on
20 pairs and prints its throughput and peak memory, which must not grow with the frame count.
Last, the aligned HQ target's bias: aligned HQ − the simulated noise-free LQ-view depth on the
objects, at conf/base's resolution and at full size (goal |mean| <= 0.2 mm, median |error| <= 0.3 mm).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from common import Record, one_core, parameters, peak_memory_mb
from depth_denoise.frames import RawFrames, write_frame_store
from depth_denoise.frames.align import Alignment
from depth_denoise.pipelines.dataset.nodes import align_frames
from depth_denoise.rig.configuration import rig_cameras, rig_extrinsic

REPEATS = 15
COUNTS = (5, 20)
BIAS_FRAMES = 8


def bias(rig, record: Record) -> None:
    """Aligned HQ − true LQ-view depth over the objects of `BIAS_FRAMES` simulated frames."""
    alignment = Alignment(lq=rig.lq, hq=rig.hq, T_lq_from_hq=rig.T_lq_from_hq)
    errors = []
    for index in range(BIAS_FRAMES):
        truth = rig.ground_truth(index)
        aligned = alignment.align(rig.render(index))
        on_objects = truth["mask"] & np.isfinite(aligned.hq_depth) & np.isfinite(truth["lq_depth"])
        errors.append(aligned.hq_depth[on_objects] - truth["lq_depth"][on_objects])
    error = np.concatenate(errors)
    where = f"aligned HQ − truth on the objects of {BIAS_FRAMES} frames at {rig.lq.width}x{rig.lq.height}"
    record.add(f"{where}: mean (goal |mean| ≤ 0.2)", error.mean(), "mm")
    record.add(f"{where}: median |error| (goal ≤ 0.3)", np.median(np.abs(error)), "mm")


def stage(raw: Path) -> None:
    """Child process: the align stage as `kedro run` runs it with one worker."""
    one_core()
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        dataset = parameters("dataset")
        stream = align_frames(RawFrames(raw), None, None, parameters("rig"), dataset["align"], dataset["calibration"],
                              1, None)
        write_frame_store(Path(tmp) / "frames.zarr", stream)
        seconds = time.perf_counter() - start
    print(seconds, peak_memory_mb())


def main() -> None:
    from depth_denoise.rig.simulated import SimulatedRig  # Open3D: kept out of the stage's memory

    one_core()
    record = Record("align")
    rig = parameters("rig")
    simulate = {**parameters("simulate"), "resolution_scale": 1.0, "num_frames": 1}
    pair = SimulatedRig.from_params(simulate, rig).render(0)
    lq, hq = rig_cameras(rig)
    alignment = Alignment(lq=lq, hq=hq, T_lq_from_hq=rig_extrinsic(rig))
    for scale in (parameters("simulate")["resolution_scale"], 1.0):
        bias(SimulatedRig.from_params({**simulate, "resolution_scale": scale, "num_frames": BIAS_FRAMES}, rig), record)
    with tempfile.TemporaryDirectory() as tmp:
        folders = {count: RawFrames(Path(tmp) / f"frames_{count}") for count in COUNTS}
        folders[COUNTS[0]].save("00000", pair)
        source = folders[COUNTS[0]].path("00000")
        for count, frames in folders.items():  # hard links: the same pair, many frames
            frames.folder.mkdir(exist_ok=True)
            for index in range(count):
                if not frames.path(f"{index:05d}").exists():
                    os.link(source, frames.path(f"{index:05d}"))
        compute, with_read = [], []
        for _ in range(REPEATS):
            start = time.perf_counter()
            alignment.align(pair)
            compute.append(time.perf_counter() - start)
            start = time.perf_counter()
            alignment.align_file(source)
            with_read.append(time.perf_counter() - start)
        pair_size = f"LQ {lq.width}x{lq.height}, HQ {hq.width}x{hq.height}, one core"
        record.add(f"alignment of one pair ({pair_size}), median of {REPEATS}", 1e3 * np.median(compute), "ms")
        record.add(f"the same with the raw .npz read, median of {REPEATS}", 1e3 * np.median(with_read), "ms")
        for count, frames in folders.items():
            result = subprocess.run([sys.executable, __file__, "--stage", str(frames.folder)],
                                    capture_output=True, text=True, check=True)
            seconds, peak = map(float, result.stdout.split()[-2:])
            record.add(f"the align stage on {count} pairs (read, align, write zarr), per pair", 1e3 * seconds / count,
                       "ms")
            record.add(f"the align stage on {count} pairs, peak memory", peak, "MB")
    record.save()


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--stage":
        stage(Path(sys.argv[2]))
    else:
        main()
