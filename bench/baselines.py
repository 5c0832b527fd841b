"""Tuning and timing of the evaluation's baselines on the data `kedro run` left in data/.

The parameters are searched on every masked frame the evaluation does not report on (neither the
test split nor the unseen objects' frames; a filter learns nothing, so training and validation
frames are fair to tune on): for each grid point, the median over frames of the masked L1
against the aligned HQ depth, beside the input's. The best go into
conf/base/parameters_evaluate.yml. When data/06_models holds a trained model, its fine-band
threshold (`train.detail_threshold_mm`) is searched the same way on the validation frames only
(the model trained on the others), the chain run as deployed: with the LQ-only mask, the LQ depth
where the mask leaves a compared pixel out. Then the time per frame of each baseline (and of the
model) at the store's resolution on one core.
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
from depth_denoise.deploy import Denoiser, deployed_depth
from depth_denoise.evaluation import RealSenseChain, bilateral, frame_metrics
from depth_denoise.frames import FrameStore

ROOT = Path(__file__).resolve().parents[1]
BILATERAL = {"diameter_px": [5, 9, 15, 25, 41], "sigma_depth_mm": [2.5, 5.0, 10.0, 20.0, 40.0],
             "sigma_space_px": [2.0, 5.0, 10.0, 20.0]}
DETAIL_THRESHOLDS_MM = [0.0, 1.0, 2.0, 4.0, 6.0, 8.0, 12.0, 16.0]
SPATIAL = {"filter_magnitude": [1, 2, 3, 5], "filter_smooth_alpha": [0.25, 0.5, 0.75, 1.0],
           "filter_smooth_delta": [4, 8, 20, 50]}


def median_l1(frames: list, estimate) -> float:
    """The median over `frames` of the masked L1 of `estimate(frame)` against the aligned HQ depth."""
    return float(np.median([frame_metrics(estimate(f), f.lq_depth, f.hq_depth, f.mask)["l1"] for f in frames]))


def search_detail_threshold(store: FrameStore, split: dict, summary: dict) -> None:
    """The deployed chain's median L1 on the validation frames for each fine-band threshold."""
    frames = [store.frame(i) for i in split["val"]]
    print(f"train.detail_threshold_mm on {len(frames)} validation frames, the deployed chain's median L1 "
          f"(input {median_l1(frames, lambda f: f.lq_depth):.3f} mm):")
    for threshold in DETAIL_THRESHOLDS_MM:
        denoiser = Denoiser.from_summary({**summary, "detail_threshold_mm": threshold}, ROOT / "data/06_models")
        l1 = median_l1(frames, lambda f, d=denoiser: deployed_depth(d, f.lq_rgb, f.lq_depth, f.lq_mask))
        print(f"  {threshold:5.1f} mm: {l1:.3f} mm")


def grid(space: dict) -> list[dict]:
    return [dict(zip(space, values, strict=True)) for values in itertools.product(*space.values())]


def main() -> None:
    one_core()
    torch.set_num_threads(1)  # more threads than cores would spin against each other
    store = FrameStore(ROOT / "data/03_masked/frames.zarr")
    split = json.loads((ROOT / "data/05_model_input/split.json").read_text())
    evaluated = {*split["test"], *split.get("test_unseen", [])}
    frames = [store.frame(i) for i in store.usable_frame_ids if i not in evaluated]
    print(f"{len(frames)} tuning frames at {store.lq_camera.width}x{store.lq_camera.height}; "
          f"input median L1 {median_l1(frames, lambda f: f.lq_depth):.3f} mm")
    results = sorted((median_l1(frames, lambda f, p=p: bilateral(f.lq_depth, **p)), p) for p in grid(BILATERAL))
    print("bilateral, best five:", *(f"  {l1:.3f} mm  {p}" for l1, p in results[:5]), sep="\n")
    configured = parameters("evaluate")["baselines"]
    chain_params = configured["realsense"]
    rows = []
    for p in grid(SPATIAL):
        chain = RealSenseChain(store.lq_camera, chain_params["stereo_baseline_mm"], p | {"holes_fill": 0},
                               chain_params["hole_filling"])
        rows.append((median_l1(frames, lambda f, c=chain: c(f.lq_depth)), p))
        chain.close()
    rows.sort(key=lambda row: row[0])
    print("realsense spatial filter, best five:", *(f"  {l1:.3f} mm  {p}" for l1, p in rows[:5]), sep="\n")

    chain = RealSenseChain(store.lq_camera, **chain_params)
    timed = {"bilateral": lambda f: bilateral(f.lq_depth, **configured["bilateral"]),
             "realsense": lambda f: chain(f.lq_depth)}
    model = ROOT / "data/06_models/model.json"
    if model.exists():
        summary = json.loads(model.read_text())
        search_detail_threshold(store, split, summary)
        denoiser = Denoiser.from_summary(summary, model.parent)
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
