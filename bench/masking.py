"""Benchmark of the object masks on the simulated rig, against its ground-truth masks.

Prints the IoU per frame (mean, median, worst) over the pixels where the aligned HQ frame has
depth (where a mask can be computed from it at all), and over every pixel; then the time per
full-size frame (1920x1080) on one core. Usage:
python bench/masking.py [frames] [resolution_scale]   (default: 40 frames at 0.5)
"""

from __future__ import annotations

import sys
import time

import numpy as np

from common import Record, one_core, parameters
from depth_denoise.frames.align import Alignment
from depth_denoise.geometry import valid_depth
from depth_denoise.masking import LqMaskParams, MaskParams, lq_object_mask, object_mask
from depth_denoise.rig.simulated import SimulatedRig


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def main() -> None:
    frames = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    scale = float(sys.argv[2]) if len(sys.argv) > 2 else 0.5
    simulate, rig_params = parameters("simulate"), parameters("rig")
    params = MaskParams.from_params(parameters("dataset")["mask"])
    rig = SimulatedRig.from_params({**simulate, "resolution_scale": scale}, rig_params)
    alignment = Alignment(lq=rig.lq, hq=rig.hq, T_lq_from_hq=rig.T_lq_from_hq)
    lq_params = LqMaskParams.from_params(parameters("dataset")["lq_mask"])
    where_hq, everywhere, lq_only = [], [], []
    for index in range(frames):
        frame, truth = alignment.align(rig.render(index)), rig.ground_truth(index)["mask"]
        mask = object_mask(frame, rig.lq, params)
        seen = valid_depth(frame.hq_depth)
        where_hq.append(iou(mask & seen, truth & seen))
        everywhere.append(iou(mask, truth))
        lq_only.append(iou(lq_object_mask(frame.lq_rgb, frame.lq_depth, rig.lq, lq_params), truth))
    record = Record("masking")
    for name, values in (("HQ-derived mask where the aligned HQ has depth", where_hq),
                         ("HQ-derived mask over every true object pixel", everywhere),
                         ("LQ-only mask over every true object pixel", lq_only)):
        where = f"IoU against the truth, {name}, {frames} frames at {rig.lq.width}x{rig.lq.height}"
        for aggregate, value in (("mean", np.mean(values)), ("median", np.median(values)), ("worst", min(values))):
            record.add(f"{where}: {aggregate} over frames", value, "")

    full = SimulatedRig.from_params({**simulate, "resolution_scale": 1.0}, rig_params)
    alignment = Alignment(lq=full.lq, hq=full.hq, T_lq_from_hq=full.T_lq_from_hq)
    aligned = [alignment.align(full.render(index)) for index in range(4)]
    one_core()
    object_mask(aligned[0], full.lq, params)  # warm-up: imports, caches
    seconds = []
    for frame in aligned:
        start = time.perf_counter()
        object_mask(frame, full.lq, params)
        seconds.append(time.perf_counter() - start)
    size = f"full size ({full.lq.width}x{full.lq.height}), one core, median of {len(seconds)} frames"
    record.add(f"HQ-derived mask, {size}", np.median(seconds), "s")
    seconds = []
    for frame in aligned:
        start = time.perf_counter()
        lq_object_mask(frame.lq_rgb, frame.lq_depth, full.lq, lq_params)
        seconds.append(time.perf_counter() - start)
    record.add(f"LQ-only mask, {size} (goal ≤ 0.5 s)", np.median(seconds), "s")
    record.save()


if __name__ == "__main__":
    main()
