"""Tuning and timing of the evaluation's baselines on the data `kedro run` left in data/.

Each baseline's parameters are searched on the validation frames (a filter learns nothing; the
test and unseen-object frames, which the evaluation reports on, are never used): for each grid
point the mean over frames of the per-frame MSE against the aligned HQ depth on the evaluated
pixels (the HQ-derived mask, both depths valid), which is the denominator-matched figure IT/OT
compares, beside the median over frames of the L1. The best by mean MSE goes into
conf/base/parameters_evaluate.yml; the median-L1 best is printed too where it differs. The
RealSense chain is searched on the depth registered to color (`realsense`) and, where the frames
carry it, on the D435's own depth frame before the registration (`realsense_native`). When
data/06_models holds a trained model, its fine-band threshold (`train.detail_threshold_mm`) is
searched the same way, the chain run as deployed (LQ-only mask). Then the time per frame of each
baseline (and of the model) at the store's resolution on one core.
Usage: python bench/baselines.py
"""

from __future__ import annotations

import itertools
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from common import Record, one_core, parameters
from depth_denoise.deploy import Denoiser, deployed_depth
from depth_denoise.evaluation import baselines, frame_metrics
from depth_denoise.frames import Frame, FrameStore

ROOT = Path(__file__).resolve().parents[1]
BILATERAL = {"diameter_px": [5, 9, 15, 25, 41], "sigma_depth_mm": [2.5, 5.0, 10.0, 20.0, 40.0, 80.0, 160.0],
             "sigma_space_px": [2.0, 5.0, 10.0, 20.0]}
DETAIL_THRESHOLDS_MM = [0.0, 1.0, 2.0, 4.0, 6.0, 8.0, 12.0, 16.0]
SPATIAL = {"filter_magnitude": [1, 2, 3, 5], "filter_smooth_alpha": [0.25, 0.5, 0.75, 1.0],
           "filter_smooth_delta": [4, 8, 20, 50]}  # librealsense's range ends at 50


def scores(frames: list[Frame], estimate: Callable[[Frame], np.ndarray]) -> tuple[float, float]:
    """(mean over frames of the MSE mm², median over frames of the L1 mm) of `estimate` against
    the aligned HQ depth on each frame's evaluated pixels."""
    rows = [frame_metrics(estimate(f), f.lq_depth, f.hq_depth, f.mask) for f in frames]
    return float(np.nanmean([r["mse"] for r in rows])), float(np.nanmedian([r["l1"] for r in rows]))


def search(name: str, frames: list[Frame], points: list[dict], method: Callable[[dict], Callable],
           record: Record) -> dict:
    """Score `method(point)` for every point; print the best five by mean MSE and the median-L1
    best where it differs, record the best's; return the best point by mean MSE."""
    rows = []
    for point in points:
        estimate = method(point)
        rows.append((*scores(frames, estimate), point))
        getattr(estimate, "close", lambda: None)()
    by_mse = sorted(rows, key=lambda row: row[0])
    print(f"{name}, best five by mean MSE:",
          *(f"  {mse:8.2f} mm² (median L1 {l1:.3f} mm)  {p}" for mse, l1, p in by_mse[:5]), sep="\n")
    by_l1 = min(rows, key=lambda row: row[1])
    if by_l1[2] != by_mse[0][2]:
        print(f"  tuned for median L1 instead: {by_l1[1]:.3f} mm (mean MSE {by_l1[0]:.2f} mm²)  {by_l1[2]}")
    where = f"validation frames' evaluated pixels, {name}"
    record.add(f"{where}, best by the mean over frames of the MSE {by_mse[0][2]}", by_mse[0][0], "mm²")
    record.add(f"{where}, best by the median over frames of the L1 {by_l1[2]}", by_l1[1], "mm")
    return by_mse[0][2]


def grid(space: dict) -> list[dict]:
    return [dict(zip(space, values, strict=True)) for values in itertools.product(*space.values())]


def main() -> None:
    one_core()
    torch.set_num_threads(1)  # more threads than cores would spin against each other
    store = FrameStore(ROOT / "data/03_masked/frames.zarr")
    split = json.loads((ROOT / "data/05_model_input/split.json").read_text())
    frames = [store.frame(i) for i in split["val"] if i not in store.empty_frames]
    mse, l1 = scores(frames, lambda f: f.lq_depth)
    record = Record("baselines")
    where = f"{len(frames)} validation frames at {store.lq_camera.width}x{store.lq_camera.height}, evaluated pixels"
    record.add(f"{where}: the input, MSE, mean over frames", mse, "mm²")
    record.add(f"{where}: the input, L1, median over frames", l1, "mm")
    configured = parameters("evaluate")["baselines"]
    camera, stream = store.lq_camera, store.lq_depth

    def one(name: str, params: dict) -> Callable[[Frame], np.ndarray]:
        return baselines(camera, {name: params}, stream)[name]

    search("bilateral", frames, grid(BILATERAL), lambda p: one("bilateral", p), record)
    names = ["realsense"] + (["realsense_native"] if stream is not None else [])
    for name in names:
        chain = configured[name]
        search(f"{name} spatial filter", frames, grid(SPATIAL),
               lambda p, c=chain, n=name: one(n, c | {"spatial": p | {"holes_fill": 0}}), record)

    methods = baselines(camera, configured, stream)
    model = ROOT / "data/06_models/model.json"
    if model.exists():
        summary = json.loads(model.read_text())
        for threshold in DETAIL_THRESHOLDS_MM:
            denoiser = Denoiser.from_summary({**summary, "detail_threshold_mm": threshold}, model.parent)
            mse, l1 = scores(frames, lambda f, d=denoiser: deployed_depth(d, f.lq_rgb, f.lq_depth, f.lq_mask))
            chain = f"{where}: the deployed chain with train.detail_threshold_mm {threshold:g}"
            record.add(f"{chain}, MSE, mean over frames", mse, "mm²")
            record.add(f"{chain}, L1, median over frames", l1, "mm")
        denoiser = Denoiser.from_summary(summary, model.parent)
        methods["model (CPU)"] = lambda f: denoiser(f.lq_rgb, f.lq_depth, f.mask)
    for name, run in methods.items():
        run(frames[0])
        seconds = []
        for frame in frames:
            start = time.perf_counter()
            run(frame)
            seconds.append(time.perf_counter() - start)
        record.add(f"{name} on one frame, one core, median of {len(seconds)}", 1e3 * np.median(seconds), "ms")
    record.save()


if __name__ == "__main__":
    main()
