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

from common import one_core, parameters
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
    print(f"masks of {frames} frames at LQ {rig.lq.width}x{rig.lq.height}, IoU against the ground truth:")
    for name, values in (("where the aligned HQ has depth", where_hq), ("over every pixel", everywhere),
                         ("LQ-only mask, every pixel", lq_only)):
        worst = int(np.argmin(values))
        print(f"  {name:<32} mean {np.mean(values):.3f}, median {np.median(values):.3f}, "
              f"worst {values[worst]:.3f} (frame {worst:05d})")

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
    print(f"  full size (LQ {full.lq.width}x{full.lq.height}), one core: median {np.median(seconds):.2f} s per frame "
          f"(max {max(seconds):.2f} s, {len(seconds)} frames)")
    seconds = []
    for frame in aligned:
        start = time.perf_counter()
        lq_object_mask(frame.lq_rgb, frame.lq_depth, full.lq, lq_params)
        seconds.append(time.perf_counter() - start)
    print(f"  LQ-only mask, full size, one core: median {np.median(seconds):.2f} s per frame (goal <= 0.5 s)")


if __name__ == "__main__":
    main()
