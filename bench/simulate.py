"""Benchmark of the simulated rig against measurements: both LQ models side by side.

- The default data (after `make demo` or `kedro run --pipeline=dataset`), on the evaluated
  region of its test split (the same pixels as metrics.json's `input_target`: the HQ-derived
  mask after its LQ refinement, where both depths are valid): the median over frames of the
  per-frame L1 and the mean over frames of the per-frame MSE of the LQ depth against the aligned
  HQ, the paper's error bins, the share of the squared error in the edge band (within 2 px of a
  depth edge of the aligned HQ or of the mask's border), and the aligned HQ's own error against
  the simulated truth there (the floor a denoiser is judged against).
- Objects: per frame, |LQ depth - HQ depth aligned through the true extrinsic| over the true
  object pixels where both are valid, on the default scenes: the median over frames of the
  per-frame mean (L1) and the mean over frames of the per-frame MSE, beside the paper's real
  data (9.8 mm, 261 mm²; goal 5-15 mm and 130-520 mm²), the share and mean of the pixels in the
  paper's error bins, and MSE / L1² (the tail: 2.7 in the paper).
- Flat wall at 0.3-2 m, turned 5°, on the depth stream (Intel's test: RMS after a plane fit):
  RMS beside Intel's model z² 0.08 / (f b) (goal within ±30 %). For the active-stereo unit that
  goal is read at 0.1 mm depth units, as Intel advises for near range (the model is the matching's
  noise, which the default 1 mm unit's rounding hides near the camera), and the 1 mm stream is set
  beside the model with that rounding added. The mean bias beside the unit's prediction and as a
  share of the distance (Intel's Z-accuracy: ≤ 2 %), the fill rate at 1 m (goal ≥ 99 %), and on a
  black wall (IR reflectance 0.03); a wall turned 30° at 1 m with and without the sub-pixel
  estimator's pull towards whole pixels (its size is assumed: this is what it gives).
- A depth step (a 10 cm square 0.5 m before a wall at 1 m): the foreground's fattening past its
  right edge and the invalid band left of it, in depth-imager pixels, beside the band the
  geometry predicts (f b (1/z_near - 1/z_far)).
- Speed: one full-size pair (1920x1080 + 1920x1200, both models' casts included) on one core.

Writes bench/out/simulate_errors.png. Usage: python bench/simulate.py [frames] [resolution_scale]
(default: 24 frames at 0.25, the default data's scale).
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from common import Record, one_core, parameters  # noqa: E402
from depth_denoise.evaluation.metrics import compared_pixels  # noqa: E402
from depth_denoise.evaluation.regions import edge_band  # noqa: E402
from depth_denoise.frames import FrameStore, NpzFolder  # noqa: E402
from depth_denoise.frames.align import Alignment  # noqa: E402
from depth_denoise.geometry import look_at  # noqa: E402
from depth_denoise.rig.active_stereo import ActiveStereoModel, intel_rms_mm, plane_residual_rms  # noqa: E402
from depth_denoise.rig.scene import BOARD, Board, Scene  # noqa: E402
from depth_denoise.rig.simulated import LQ_MODELS, SimulatedRig  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench" / "out"
PAPER = {"l1": 9.8, "mse": 261.17, "bin_0_10": 4.3, "bin_10_20": 14.0}  # paper: input vs target
DISTANCES = (0.3, 0.4, 0.5, 0.7, 1.0, 1.3, 1.6, 2.0)
#: the depth unit Intel advises for near range (librealsense #6104, #5487): Intel's RMS model is the
#: matching's noise alone, which the default 1 mm unit's rounding (0.29 mm RMS) hides below 0.4 m
FINE_UNIT_MM = 0.1


def bins(error: np.ndarray, record: Record, where: str) -> None:
    """Records the share of the pixels and the mean |error| (mm) in the paper's bins."""
    for low, high, paper in ((0, 10, PAPER["bin_0_10"]), (10, 20, PAPER["bin_10_20"]), (20, np.inf, None)):
        inside = (error >= low) & (error < high)
        record.add(f"{where}, bin [{low},{high}) mm: share of the pixels", 100 * inside.mean(), "%")
        record.add(f"{where}, bin [{low},{high}) mm: mean over its pixels"
                   + (f" [the paper's {paper}]" if paper else ""), error[inside].mean(), "mm")


def evaluated_region(data: Path, record: Record) -> None:
    """Records the default data's error on the evaluated region of its test split."""
    store_path, split_path = data / "03_masked" / "frames.zarr", data / "05_model_input" / "split.json"
    if not (store_path.exists() and split_path.exists()):
        print(f"  evaluated region: no {store_path} and {split_path} (run make demo first; skipped)")
        return
    store, truth = FrameStore(store_path), NpzFolder(data / "01_raw" / "ground_truth")
    frame_ids = json.loads(split_path.read_text())["test"]
    l1, mse, floor_l1, floor_mse, errors, edge_se, all_se = [], [], [], [], [], 0.0, 0.0
    for frame_id in frame_ids:
        frame = store.frame(frame_id)
        pixels = compared_pixels(frame.lq_depth, frame.hq_depth, frame.mask)
        error = (frame.lq_depth - frame.hq_depth)[pixels].astype(np.float64)
        l1.append(np.abs(error).mean())
        mse.append((error**2).mean())
        errors.append(np.abs(error))
        edge_se += (error[edge_band(frame.hq_depth, frame.mask)[pixels]] ** 2).sum()
        all_se += (error**2).sum()
        if frame_id in truth.names and truth.load(frame_id)["lq_depth"].shape == frame.hq_depth.shape:
            floor = (frame.hq_depth - truth.load(frame_id)["lq_depth"])[pixels].astype(np.float64)
            floor_l1.append(np.nanmean(np.abs(floor)))
            floor_mse.append(np.nanmean(floor**2))
    where = f"the default data, evaluated pixels of the test split ({len(frame_ids)} frames)"
    record.add(f"{where}: L1, median over frames [the paper {PAPER['l1']}; goal 7-13]", np.median(l1), "mm")
    record.add(f"{where}: MSE, mean over frames [the paper {PAPER['mse']}; goal 180-400]", np.mean(mse), "mm²")
    record.add(f"{where}: MSE, median over frames", np.median(mse), "mm²")
    error = np.concatenate(errors)
    bins(error, record, where)
    record.add(f"{where}: pixels off by 10 mm or more (goal 25-55 %)", 100 * (error >= 10).mean(), "%")
    record.add(f"{where}: share of the squared error within 2 px of an edge", 100 * edge_se / all_se, "%")
    if floor_mse:
        record.add(f"{where}: the aligned HQ against the truth (the floor), MSE, mean over frames", np.mean(floor_mse),
                   "mm²")
        record.add(f"{where}: the floor, L1, median over frames", np.median(floor_l1), "mm")


def objects(rig: SimulatedRig, frames: int, record: Record, model: str) -> np.ndarray:
    """Records the object error statistics; returns all object pixels' |error| (mm)."""
    alignment = Alignment(lq=rig.lq, hq=rig.hq, T_lq_from_hq=rig.T_lq_from_hq)
    l1, mse, errors = [], [], []
    for index in range(frames):
        aligned, mask = alignment.align(rig.render(index)), rig.ground_truth(index)["mask"]
        both = mask & np.isfinite(aligned.lq_depth) & np.isfinite(aligned.hq_depth)
        if both.any():
            error = (aligned.lq_depth - aligned.hq_depth)[both]
            l1.append(np.abs(error).mean())
            mse.append((error**2).mean())
            errors.append(np.abs(error))
    error = np.concatenate(errors)
    median_l1, mean_mse = np.median(l1), np.mean(mse)
    where = f"{model}: true object pixels of {len(l1)} frames at {rig.lq.width}x{rig.lq.height}"
    record.add(f"{where}: L1, median over frames [the paper {PAPER['l1']}; goal 5-15]", median_l1, "mm")
    record.add(f"{where}: MSE, mean over frames [the paper {PAPER['mse']}; goal 130-520]", mean_mse, "mm²")
    bins(error, record, where)
    return error


def wall_error(rig: SimulatedRig, distance: float, yaw_deg: float = 5.0) -> np.ndarray:
    """Depth - truth (mm) over the middle half of a wall `distance` m away, turned `yaw_deg`: of
    the active-stereo D435's depth stream (its left imager, as Intel measures), of the additive
    model's depth aligned to color (it has no stream of its own)."""
    if isinstance(rig.stereo, ActiveStereoModel):
        rng = np.random.default_rng(0)
        depth, truth = rig.stereo.wall_depth(distance, yaw_deg, rig.params.texture_frequency, rng)
    else:
        pair, truth, _ = rig.render_wall(distance, yaw_deg=yaw_deg)
        depth = pair.lq_depth
    h, w = truth.shape
    return (depth - truth)[h // 4 : 3 * h // 4, w // 4 : 3 * w // 4]


def flat_wall(rig: SimulatedRig, simulate: dict, rig_params: dict, record: Record, name: str) -> None:
    model = rig.stereo
    wall = f"{name}: flat wall turned 5°"
    unit = isinstance(model, ActiveStereoModel)
    stereo = simulate["active_stereo"]
    fine = SimulatedRig.from_params({**simulate, "active_stereo": {**stereo, "depth_unit_mm": FINE_UNIT_MM}},
                                    rig_params) if unit else None  # the unit at 0.1 mm depth units
    for distance in DISTANCES:
        error = wall_error(rig, distance)
        rms = plane_residual_rms(error)
        intel = intel_rms_mm(distance, model.depth_imagers(1.0)[0].fx, model.baseline_m)
        at = f"{wall} at {distance} m"
        record.add(f"{at}: RMS after a plane fit", rms, "mm")
        if unit:  # the goal is read at 0.1 mm units; the 1 mm stream against the model with its rounding
            quantized = np.hypot(intel, model.depth_unit_mm / np.sqrt(12))
            record.add(f"{at}: RMS against Intel's model with the {model.depth_unit_mm:g} mm depth unit's rounding "
                       f"({quantized:.2f} mm)", 100 * (rms / quantized - 1), "%")
            at += f", {FINE_UNIT_MM:g} mm depth units"
            rms = plane_residual_rms(wall_error(fine, distance))
            record.add(f"{at}: RMS after a plane fit", rms, "mm")
        record.add(f"{at}: RMS against Intel's model ({intel:.2f} mm; goal ±30 %)", 100 * (rms / intel - 1), "%")
        bias = np.nanmean(error)
        predicted = f" (the unit predicts {model.bias_mm(distance):+.1f} mm)" if unit else ""
        record.add(f"{wall} at {distance} m: mean bias{predicted}", bias, "mm")
        record.add(f"{wall} at {distance} m: mean bias relative to the distance (Intel: ≤ 2 %)", bias / distance / 10,
                   "%")
        if distance == 1.0:
            record.add(f"{wall} at 1 m: fill (goal ≥ 99 %)", 100 * np.isfinite(error).mean(), "%")
    if not unit:
        return
    materials = {**stereo["materials"], "wall": {**stereo["materials"]["wall"], "reflectance": 0.03}}
    black = SimulatedRig.from_params({**simulate, "active_stereo": {**stereo, "materials": materials}}, rig_params)
    black_fill = np.isfinite(wall_error(black, 1.0)).mean()
    record.add(f"{name}: black wall (IR reflectance 0.03) at 1 m: fill", 100 * black_fill, "%")
    linear = SimulatedRig.from_params({**simulate, "active_stereo": {
        **stereo, "matcher": {**stereo["matcher"], "subpixel_locking_px": 0.0}}}, rig_params)
    pulled, straight = (plane_residual_rms(wall_error(r, 1.0, 30.0)) for r in (rig, linear))
    turned = f"{name}: wall turned 30° at 1 m, RMS after a plane fit"
    record.add(f"{turned}, with the estimator's pull of {model.matcher.subpixel_locking_px} px (assumed)", pulled, "mm")
    record.add(f"{turned}, without the pull", straight, "mm")


def depth_step(rig: SimulatedRig, record: Record, name: str) -> None:
    camera = look_at(np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0]))
    pose = camera.copy()
    pose[:3, 3] = [0.0, 0.5, 1.0]
    board = Board(pose=pose, size=(0.1, 0.1), image=np.full((8, 8), 200, np.uint8))
    scene = Scene([], 1.0, rig.params.texture_frequency, board, table=False)
    model = rig.stereo
    if not isinstance(model, ActiveStereoModel):
        print("  depth step: the additive model has no depth-imager output of its own (skipped)")
        return
    depth, hits = model.depth(scene, camera, np.random.default_rng(0))
    fattened, band, rows = 0, 0, np.flatnonzero((hits.labels == BOARD).any(axis=1))
    for row in rows:
        columns = np.flatnonzero(hits.labels[row] == BOARD)
        right, left = depth[row, columns[-1] + 1 : columns[-1] + 21], depth[row, columns[0] - 40 : columns[0]]
        fattened += np.argmax(~(right < 750)) if (right < 750).any() else 0
        band += (~(left > 750)).sum()
    expected = model.imager.fx * model.baseline_m * (1 / 0.5 - 1 / 1.0)
    step = f"{name}: depth step 0.5 → 1 m"
    record.add(f"{step}: foreground fattened past its right edge", fattened / len(rows), "px")
    record.add(f"{step}: band left of it without the wall's depth (the geometry occludes {expected:.1f} px)",
               band / len(rows), "px")


def speed(simulate: dict, rig_params: dict, record: Record) -> None:
    cores, threads = os.sched_getaffinity(0), cv2.getNumThreads()
    one_core()
    cv2.setNumThreads(1)
    rig = SimulatedRig.from_params({**simulate, "resolution_scale": 1.0}, rig_params)
    rig.render(0)  # meshes and ray caches loaded once per process, as in a long run
    seconds = []
    for index in range(1, 4):
        start = time.perf_counter()
        rig.render(index)
        seconds.append(time.perf_counter() - start)
    record.add(f"{simulate['lq_model']}: one full-size pair (LQ {rig.lq.width}x{rig.lq.height} + HQ "
               f"{rig.hq.width}x{rig.hq.height}) on one core, median of {len(seconds)} (goal ≤ 3 s)",
               np.median(seconds), "s")
    os.sched_setaffinity(0, cores)
    cv2.setNumThreads(threads)


def main() -> None:
    frames = int(sys.argv[1]) if len(sys.argv) > 1 else 24
    scale = float(sys.argv[2]) if len(sys.argv) > 2 else 0.25
    simulate, rig_params = parameters("simulate"), parameters("rig")
    record = Record("simulate")
    evaluated_region(ROOT / "data", record)
    figure, axes = plt.subplots(1, len(LQ_MODELS), figsize=(11, 4), sharey=True)
    for model, axis in zip(LQ_MODELS, axes, strict=True):
        rig = SimulatedRig.from_params({**simulate, "resolution_scale": scale, "lq_model": model}, rig_params)
        if model == "active_stereo":
            print(f"the unit: {rig.stereo.unit}")
        error = objects(rig, frames, record, model)
        flat_wall(rig, {**simulate, "resolution_scale": scale, "lq_model": model}, rig_params, record, model)
        depth_step(rig, record, model)
        axis.hist(np.clip(error, 0, 60), bins=120, color="tab:blue")
        axis.set(title=model, xlabel="|LQ - aligned HQ| on object pixels (mm, clipped at 60)", yscale="log")
    axes[0].set_ylabel("pixels")
    OUT.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(OUT / "simulate_errors.png", dpi=100)
    print(f"histograms: {OUT / 'simulate_errors.png'}")
    for model in LQ_MODELS:
        speed({**simulate, "lq_model": model}, rig_params, record)
    record.save()


if __name__ == "__main__":
    main()
