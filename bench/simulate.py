"""Benchmark of the simulated rig: realism against the paper's real data, and speed.

Realism, measured like the paper: per frame, the mean |LQ depth - HQ depth aligned through the
true extrinsic| over object pixels where both are valid; printed with the median over frames,
the mean error of pixels in the paper's [0, 10) and [10, 20) mm bins, the share above 10 mm and
how much of it lies at object edges; then the depth RMS on a flat wall at 1 m against the
model's prediction, and the HQ RMS. Speed: one full-size pair (1920x1080 + 1920x1200, noise and
shadow casts included) and its peak memory. Writes bench/out/simulate_errors.png.

Usage: python bench/simulate.py [frames] [resolution_scale]   (default: 40 frames at 0.5)
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from common import parameters, peak_memory_mb  # noqa: E402
from depth_denoise.frames.align import Alignment  # noqa: E402
from depth_denoise.rig.simulated import SimulatedRig  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench" / "out"
PAPER = {"median": 9.8, "bin_0_10": 4.0, "bin_10_20": 14.0}






def realism(rig: SimulatedRig, frames: int) -> None:
    alignment = Alignment(lq=rig.lq, hq=rig.hq, T_lq_from_hq=rig.T_lq_from_hq)
    # "at an edge": within the block-matching window's reach of an object's outline, in LQ pixels
    reach = int(np.ceil(rig.stereo.window_px / 2 * rig.lq.fx / rig.stereo.depth_imager.fx))
    ring = np.ones((2 * reach + 1, 2 * reach + 1), np.uint8)
    per_frame, errors, at_edges = [], [], []
    for index in range(frames):
        pair, truth = rig.render(index), rig.ground_truth(index)
        aligned = alignment.align(pair)
        mask = truth["mask"]
        edges = cv2.dilate(mask.astype(np.uint8), ring) > cv2.erode(mask.astype(np.uint8), ring)
        both = mask & np.isfinite(aligned.lq_depth) & np.isfinite(aligned.hq_depth)
        if not both.any():
            continue
        error = np.abs(aligned.lq_depth - aligned.hq_depth)[both]
        per_frame.append(error.mean())
        errors.append(error)
        at_edges.append(edges[both])
    errors, at_edges = np.concatenate(errors), np.concatenate(at_edges)
    low, mid, high = errors < 10, (errors >= 10) & (errors < 20), errors >= 20
    print(f"realism, {len(per_frame)} frames at LQ {rig.lq.width}x{rig.lq.height} (paper's real data in brackets):")
    print(f"  per-frame mean |LQ - aligned HQ| on objects: median {np.median(per_frame):.1f} mm "
          f"[{PAPER['median']}], quartiles {np.percentile(per_frame, 25):.1f}-{np.percentile(per_frame, 75):.1f} mm")
    print(f"  bin [0,10) mm: {low.mean():5.1%} of pixels, mean {errors[low].mean():.1f} mm [{PAPER['bin_0_10']}]")
    print(f"  bin [10,20) mm: {mid.mean():5.1%} of pixels, mean {errors[mid].mean():.1f} mm [{PAPER['bin_10_20']}]")
    print(f"  bin [20,inf) mm: {high.mean():5.1%} of pixels, mean {errors[high].mean():.1f} mm")
    print(f"  errors above 10 mm within {reach} px of an object edge: {at_edges[errors >= 10].mean():.1%} "
          f"(edge pixels are {at_edges.mean():.1%} of all)")
    OUT.mkdir(parents=True, exist_ok=True)
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    left.hist(np.clip(errors, 0, 60), bins=120, color="tab:blue")
    left.set(xlabel="|LQ - aligned HQ| on object pixels (mm, clipped at 60)", ylabel="pixels", yscale="log")
    for edge in (10, 20):
        left.axvline(edge, color="k", lw=0.8, ls="--")
    right.hist(per_frame, bins=20, color="tab:orange")
    right.axvline(np.median(per_frame), color="k", lw=1, label=f"median {np.median(per_frame):.1f} mm")
    right.axvline(PAPER["median"], color="tab:red", lw=1, ls="--", label=f"paper {PAPER['median']} mm")
    right.set(xlabel="per-frame mean error (mm)", ylabel="frames")
    right.legend()
    figure.tight_layout()
    figure.savefig(OUT / "simulate_errors.png", dpi=100)
    print(f"  histogram: {OUT / 'simulate_errors.png'}")


def flat_wall(rig: SimulatedRig) -> None:
    pair, lq_truth, hq_truth = rig.render_wall(1.0)
    h, w = lq_truth.shape
    centre = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
    lq = np.sqrt(np.nanmean((pair.lq_depth - lq_truth)[centre] ** 2))
    h, w = hq_truth.shape
    centre = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
    hq = np.sqrt(np.nanmean((pair.hq_depth - hq_truth)[centre] ** 2))
    predicted = rig.stereo.rms_mm(1.0)
    print(f"flat wall at 1 m: LQ RMS {lq:.2f} mm, model {predicted:.2f} mm ({lq / predicted - 1:+.0%}); "
          f"HQ RMS {hq:.2f} mm")


def speed(simulate: dict, rig_params: dict) -> None:
    rig = SimulatedRig.from_params({**simulate, "resolution_scale": 1.0}, rig_params)
    rig.render(0)  # meshes and ray caches loaded once per process, as in a long run
    seconds = []
    for index in range(1, 4):
        start = time.perf_counter()
        rig.render(index)
        seconds.append(time.perf_counter() - start)
    print(f"one full-size pair (LQ {rig.lq.width}x{rig.lq.height} + HQ {rig.hq.width}x{rig.hq.height}): "
          f"median {np.median(seconds):.2f} s of {len(seconds)} (first frame, loading meshes, excluded); "
          f"peak memory {peak_memory_mb():.0f} MB")


def main() -> None:
    frames = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    scale = float(sys.argv[2]) if len(sys.argv) > 2 else 0.5
    simulate, rig_params = parameters("simulate"), parameters("rig")
    rig = SimulatedRig.from_params({**simulate, "resolution_scale": scale}, rig_params)
    realism(rig, frames)
    flat_wall(rig)
    speed(simulate, rig_params)


if __name__ == "__main__":
    main()
