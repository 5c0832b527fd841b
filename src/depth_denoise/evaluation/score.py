"""The evaluation of a model and the baselines on test frames: predictions, then metrics."""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from depth_denoise.errors import InputError
from depth_denoise.evaluation.metrics import METRICS, compared_pixels, frame_metrics, it_ot_percent, summarize
from depth_denoise.files import NpzStream
from depth_denoise.frames import FrameStore, NpzFolder
from depth_denoise.geometry import Camera
from depth_denoise.params import parse_params

logger = logging.getLogger(__name__)

INPUT, PREDICTION = "input", "prediction"
TARGET, GROUND_TRUTH = "target", "ground_truth"


@dataclass(frozen=True)
class EvaluateParams:
    """`evaluate`: the figures, and the baselines by name with their own parameters."""

    error_maps: int  # error-map PNGs of the first test frames
    crop_margin_px: int  # figures show the objects' bounding box grown by this
    baselines: dict[str, dict[str, Any]]

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> EvaluateParams:
        """From `evaluate`; raises naming a missing or unknown parameter."""
        return parse_params(cls, params, "evaluate")


def predict_frames(store: FrameStore, frame_ids: list[str], denoiser: Callable[..., np.ndarray],
                   methods: dict[str, Callable[[np.ndarray], np.ndarray]]) -> NpzStream:
    """Per frame, lazily: `prediction` (the model's depth) and one (H,W) depth (mm) per baseline."""

    def items() -> Iterator[dict[str, np.ndarray]]:
        try:
            for frame_id in frame_ids:
                frame = store.frame(frame_id)
                yield {PREDICTION: denoiser(frame.lq_rgb, frame.lq_depth, frame.mask)} | {
                    name: method(frame.lq_depth) for name, method in methods.items()}
        finally:
            for method in methods.values():  # a method holding a device (the RealSense chain) closes it
                getattr(method, "close", lambda: None)()

    return NpzStream(list(frame_ids), items())


def ground_truth_depths(ground_truth: NpzFolder, frame_ids: list[str], recorded_lq: Camera | None,
                        store_lq: Camera) -> Callable[[str], np.ndarray] | None:
    """The noise-free LQ depth of each frame in the frames' (possibly cropped) view, or None when
    the ground truth does not cover the frames (real captures)."""
    missing = sorted(set(frame_ids) - set(ground_truth.names))
    if missing or recorded_lq is None:
        if ground_truth.names:
            logger.warning("%s: no ground truth for frames %s; evaluated against the HQ depth only",
                           ground_truth.folder, ", ".join(missing[:5]))
        return None
    u0, v0 = round(recorded_lq.cx - store_lq.cx), round(recorded_lq.cy - store_lq.cy)

    def depth(frame_id: str) -> np.ndarray:
        full = ground_truth.load(frame_id)["lq_depth"]
        cropped = full[v0:v0 + store_lq.height, u0:u0 + store_lq.width]
        if cropped.shape != store_lq.shape:
            raise InputError(f"{ground_truth.folder / frame_id}.npz: a {full.shape} ground truth does not hold the "
                             f"{store_lq.shape} frames at offset ({u0}, {v0})")
        return cropped

    return depth


def measure(store: FrameStore, frame_ids: list[str], predictions: NpzFolder,
            ground_truth: Callable[[str], np.ndarray] | None) -> pd.DataFrame:
    """One row per frame, reference (`target`: aligned HQ depth; `ground_truth` when given) and
    method (`input`, `prediction`, each baseline) with the `frame_metrics` and the pixel count."""
    rows = []
    for frame_id in tqdm(frame_ids, desc="metrics", unit="frame"):
        frame = store.frame(frame_id)
        estimates = {INPUT: frame.lq_depth} | predictions.load(frame_id)
        references = {TARGET: frame.hq_depth} | ({GROUND_TRUTH: ground_truth(frame_id)} if ground_truth else {})
        for reference_name, reference in references.items():
            pixels = int(compared_pixels(frame.lq_depth, reference, frame.mask).sum())
            for method, estimate in estimates.items():
                try:
                    values = frame_metrics(estimate, frame.lq_depth, reference, frame.mask)
                except ValueError as error:
                    raise InputError(f"frame {frame_id}, {method} against the {reference_name}: {error}") from None
                rows.append({"frame_id": frame_id, "reference": reference_name, "method": method, "pixels": pixels}
                            | values)
    return pd.DataFrame(rows)


def report(table: pd.DataFrame, checkpoint: str) -> dict[str, Any]:
    """metrics.json: the metric maps ({metric: {median, mean}}) of the input and prediction
    against the target, of each baseline (with its IT/OT), the model's IT/OT (%), and the same
    against the simulated ground truth when measured."""
    methods = [m for m in table["method"].unique() if m not in (INPUT, PREDICTION)]
    target = table[table["reference"] == TARGET]
    result: dict[str, Any] = {
        "test_frames": sorted(target["frame_id"].unique().tolist()),
        "checkpoint": checkpoint,
        "compared_pixels": int(target.loc[target["method"] == INPUT, "pixels"].sum()),
        "input_target": summarize(target, INPUT),
        "prediction_target": summarize(target, PREDICTION),
        "it_ot_percent": it_ot_percent(target, PREDICTION),
        "baselines": {m: summarize(target, m) | {"it_ot_percent": it_ot_percent(target, m)} for m in methods},
    }
    truth = table[table["reference"] == GROUND_TRUTH]
    if not truth.empty:
        result["ground_truth"] = {
            "input": summarize(truth, INPUT),
            "prediction": summarize(truth, PREDICTION) | {"it_ot_percent": it_ot_percent(truth, PREDICTION)},
            "baselines": {m: summarize(truth, m) | {"it_ot_percent": it_ot_percent(truth, m)} for m in methods},
        }
    return result


def headline(metrics: dict[str, Any]) -> str:
    """Tables of the median metrics (mm; MSE mm²) and IT/OT of each method, against the HQ depth
    and (when measured) the ground truth."""
    sections = [("vs HQ depth", metrics["input_target"],
                 metrics["prediction_target"] | {"it_ot_percent": metrics["it_ot_percent"]}, metrics["baselines"])]
    if "ground_truth" in metrics:
        truth = metrics["ground_truth"]
        sections.append(("vs ground truth", truth["input"], truth["prediction"], truth["baselines"]))
    lines = []
    for title, inputs, prediction, others in sections:
        lines.append(f"{'median ' + title:<22}" + "".join(f"{n:>10}" for n in (*METRICS, "IT/OT %")))
        for name, values in ({"input": inputs, "prediction": prediction} | others).items():
            cells = [values[n]["median"] for n in METRICS] + [values.get("it_ot_percent")]
            lines.append(f"{name:<22}" + "".join(f"{'-':>10}" if c is None else f"{c:>10.2f}" for c in cells))
    return "\n".join(lines)
