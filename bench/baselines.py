"""Tuning and timing of the evaluation's baselines on the data `kedro run` left in data/.

The parameters are searched on every masked frame outside the test split (a filter learns
nothing, so training and validation frames are fair to tune on): for each grid point, the median
over frames of the masked L1 against the aligned HQ depth, beside the input's. The best go into
conf/base/parameters_evaluate.yml. Then the time per frame of each baseline (and of the model,
when data/06_models holds one) at the store's resolution on one core.
Usage: python bench/baselines.py
"""

from __future__ import annotations

import itertools
import json
import time
from pathlib import Path

import numpy as np
import torch

from common import one_core, parameters
from depth_denoise.evaluation import RealSenseChain, bilateral, frame_metrics
from depth_denoise.frames import FrameStore
from depth_denoise.model.predict import Denoiser

ROOT = Path(__file__).resolve().parents[1]
BILATERAL = {"diameter_px": [5, 9, 15, 25, 41], "sigma_depth_mm": [2.5, 5.0, 10.0, 20.0, 40.0],
             "sigma_space_px": [2.0, 5.0, 10.0, 20.0]}
SPATIAL = {"filter_magnitude": [1, 2, 3, 5], "filter_smooth_alpha": [0.25, 0.5, 0.75, 1.0],
           "filter_smooth_delta": [4, 8, 20, 50]}


def median_l1(frames: list, method) -> float:
    return float(np.median([frame_metrics(method(f.lq_depth), f.lq_depth, f.hq_depth, f.mask)["l1"] for f in frames]))


def grid(space: dict) -> list[dict]:
    return [dict(zip(space, values, strict=True)) for values in itertools.product(*space.values())]


def main() -> None:
    one_core()
    torch.set_num_threads(1)  # more threads than cores would spin against each other
    store = FrameStore(ROOT / "data/03_masked/frames.zarr")
    test = set(json.loads((ROOT / "data/05_model_input/split.json").read_text())["test"])
    frames = [store.frame(i) for i in store.usable_frame_ids if i not in test]
    print(f"{len(frames)} tuning frames at {store.lq_camera.width}x{store.lq_camera.height}; "
          f"input median L1 {median_l1(frames, lambda d: d):.3f} mm")
    results = sorted((median_l1(frames, lambda d, p=p: bilateral(d, **p)), p) for p in grid(BILATERAL))
    print("bilateral, best five:", *(f"  {l1:.3f} mm  {p}" for l1, p in results[:5]), sep="\n")
    configured = parameters("evaluate")["baselines"]
    chain_params = configured["realsense"]
    rows = []
    for p in grid(SPATIAL):
        chain = RealSenseChain(store.lq_camera, chain_params["stereo_baseline_mm"], p | {"holes_fill": 0},
                               chain_params["hole_filling"])
        rows.append((median_l1(frames, chain), p))
        chain.close()
    rows.sort(key=lambda row: row[0])
    print("realsense spatial filter, best five:", *(f"  {l1:.3f} mm  {p}" for l1, p in rows[:5]), sep="\n")

    chain = RealSenseChain(store.lq_camera, **chain_params)
    timed = {"bilateral": lambda f: bilateral(f.lq_depth, **configured["bilateral"]),
             "realsense": lambda f: chain(f.lq_depth)}
    model = ROOT / "data/06_models/model.json"
    if model.exists():
        summary = json.loads(model.read_text())
        denoiser = Denoiser(model.parent / summary["checkpoint"], summary["image_scale"])
        timed["model (CPU)"] = lambda f: denoiser(f.lq_rgb, f.lq_depth, f.mask)
    for name, run in timed.items():
        run(frames[0])
        seconds = []
        for frame in frames:
            start = time.perf_counter()
            run(frame)
            seconds.append(time.perf_counter() - start)
        print(f"{name}: {1e3 * np.median(seconds):.1f} ms per frame (median of {len(seconds)})")


if __name__ == "__main__":
    main()
