"""The evaluation of a model and the baselines on test frames: predictions, then metrics."""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import partial
from typing import Any, Literal

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from depth_denoise import metrics_layout
from depth_denoise.deploy.chain import deployed_depth, with_lq_depth
from depth_denoise.deploy.denoiser import ABLATIONS
from depth_denoise.errors import InputError
from depth_denoise.evaluation.baselines import Method
from depth_denoise.evaluation.metrics import (
    METRICS,
    compared_pixels,
    frame_metrics,
    it_ot_ci95,
    it_ot_percent,
    median_ci95,
    paired_difference_ci95,
    summarize,
)
from depth_denoise.evaluation.regions import edge_band
from depth_denoise.files import NpzStream
from depth_denoise.frames import FrameStore, NpzFolder
from depth_denoise.geometry import Camera, rescale, trusted_region
from depth_denoise.metrics_layout import (
    DEPLOYED,
    GROUND_TRUTH,
    GROUND_TRUTH_FULL,
    INPUT,
    PREDICTION,
    TARGET,
    TARGET_TRUSTED,
)
from depth_denoise.params import Section

logger = logging.getLogger(__name__)

TRUTH = "truth"  # the simulated truth scored as a method against the aligned HQ: the floor
TARGET_EDGE, TARGET_INTERIOR = "target_edge", "target_interior"  # the evaluated pixels in and off the edge band
TARGET_OUTSIDE_LQ_MASK = "target_outside_lq_mask"  # the evaluated pixels the LQ-only mask leaves out
PAPER_PROTOCOL, PAPER_SCALE = "paper_protocol", 0.5  # input, prediction and target resized as the paper scored
NOT_BASELINES = (INPUT, PREDICTION, DEPLOYED, TRUTH, *ABLATIONS)
#: what the LQ-only mask does in the deployed chain: lq, the model takes it; box, a model without a
#: mask channel whose refinement head denoises its bounding box; none, the whole frame is denoised
DeployedMask = Literal["lq", "box", "none"]
TEST, TEST_UNSEEN = "test", "test_unseen"  # the split's lists the evaluation reports on


@dataclass(frozen=True)
class BootstrapParams:
    """`evaluate.bootstrap`: resamples of the frames for the 95 % intervals, and their seed."""

    samples: int
    seed: int


@dataclass(frozen=True)
class EvaluateParams(Section):
    """`evaluate`: the figures, and the baselines by name with their own parameters."""

    SECTION = "evaluate"

    error_maps: int  # error-map PNGs of the first test frames
    crop_margin_px: int  # figures show the objects' bounding box grown by this
    bootstrap: BootstrapParams
    baselines: dict[str, dict[str, Any]]



def run_methods_on_frames(store: FrameStore, frame_ids: list[str], denoiser: Callable[..., np.ndarray],
                   methods: dict[str, Method]) -> NpzStream:
    """Per frame, lazily: `prediction` (the model's depth given the HQ-derived mask, as in the
    paper, and only inside it), `deployed` (the chain a D435 alone runs: the model with the LQ-only mask, or none,
    and the LQ depth unchanged where that mask leaves a pixel out) when the store has LQ masks,
    with a residual model the deployed chain's `ABLATIONS` (`fine_band_only`: the network's
    correction zero; `network_no_band`: no fine band), and one (H,W) depth (mm) per baseline (each given the frame)."""
    ablations = getattr(denoiser, "ablations", ())  # a plain function as the denoiser has none
    whole_frame = not getattr(denoiser, "uses_mask", True)

    def items() -> Iterator[dict[str, np.ndarray]]:
        try:
            for frame_id in frame_ids:
                frame = store.frame(frame_id)
                # the paper's chain has depth inside the HQ-derived mask only, whether the model takes it or not
                prediction = denoiser(frame.lq_rgb, frame.lq_depth, frame.mask)
                estimates = {PREDICTION: np.where(frame.mask, prediction, np.float32(np.nan))}
                if frame.lq_mask is not None:  # a model the mask does not change gave the whole frame already
                    estimates[DEPLOYED] = with_lq_depth(prediction, frame.lq_depth) if whole_frame \
                        else deployed_depth(denoiser, frame.lq_rgb, frame.lq_depth, frame.lq_mask)
                    for ablation in ablations:
                        estimates[ablation] = deployed_depth(partial(denoiser, ablation=ablation), frame.lq_rgb,
                                                             frame.lq_depth, frame.lq_mask)
                yield estimates | {name: method(frame) for name, method in methods.items()}
        finally:
            for method in methods.values():  # a method holding a device (the RealSense chain) closes it
                getattr(method, "close", lambda: None)()

    return NpzStream(list(frame_ids), items())


def ground_truth_views(ground_truth: NpzFolder, frame_ids: list[str], recorded_lq: Camera | None,
                       store_lq: Camera) -> Callable[[str], tuple[np.ndarray, np.ndarray]] | None:
    """Each frame's noise-free LQ depth (mm) and true object mask in the frames' (possibly
    cropped) view, or None when the ground truth does not cover the frames (real captures)."""
    missing = sorted(set(frame_ids) - set(ground_truth.names))
    if missing or recorded_lq is None:
        if ground_truth.names:
            logger.warning("%s: no ground truth for frames %s; evaluated against the HQ depth only",
                           ground_truth.folder, ", ".join(missing[:5]))
        return None
    u0, v0 = round(recorded_lq.cx - store_lq.cx), round(recorded_lq.cy - store_lq.cy)

    def view(frame_id: str) -> tuple[np.ndarray, np.ndarray]:
        truth = ground_truth.load(frame_id)
        depth, mask = (truth[key][v0:v0 + store_lq.height, u0:u0 + store_lq.width] for key in ("lq_depth", "mask"))
        if depth.shape != store_lq.shape:
            raise InputError(f"{ground_truth.folder / frame_id}.npz: a {truth['lq_depth'].shape} ground truth does "
                             f"not hold the {store_lq.shape} frames at offset ({u0}, {v0})")
        return depth, mask

    return view


def measure(store: FrameStore, sections: dict[str, list[str]], predictions: NpzFolder,
            ground_truth: Callable[[str], tuple[np.ndarray, np.ndarray]] | None) -> pd.DataFrame:
    """One row per frame, reference and method (`input`, `prediction`, each baseline) with the
    `frame_metrics`, the pixel count and the frame's section (`test`, `test_unseen`). References:
    `target` (the aligned HQ depth) over the HQ-derived mask, and over its pixels in the edge band
    (`target_edge`: `regions.edge_band`) and off it (`target_interior`), over the trusted region
    (`target_trusted`, where the store has the HQ mask before refinement; every method but the
    prediction, which has depth only inside the refined mask), and the input and the
    prediction against it all area-resized to 0.5 (`paper_protocol`, the original evaluation's
    scale); `ground_truth` (the
    noise-free depth) over the HQ-derived mask, where the truth is also scored as the method
    `truth` against the target (the floor); `ground_truth_full_mask` over the whole true object
    mask, where an estimate without depth (outside its mask) counts as the input left unchanged;
    where the store has LQ-only masks, the input and the prediction over the evaluated pixels that
    mask leaves out (`target_outside_lq_mask`: the deployed chain keeps the input there)."""
    rows = []
    frames = [(section, frame_id) for section, frame_ids in sections.items() for frame_id in frame_ids]
    for section, frame_id in tqdm(frames, desc="metrics", unit="frame"):
        frame = store.frame(frame_id, native=False)
        estimates = {INPUT: frame.lq_depth} | predictions.load(frame_id)
        band = edge_band(frame.hq_depth, frame.mask)
        small = {name: rescale(estimates[name], PAPER_SCALE) for name in (INPUT, PREDICTION)}  # the paper's scale
        lq, hq = frame.lq_depth, frame.hq_depth
        truth = ground_truth(frame_id) if ground_truth else None
        floor = {} if truth is None else {TRUTH: truth[0]}  # the truth scored against the target
        references = {TARGET: (lq, hq, frame.mask, estimates | floor),
                      PAPER_PROTOCOL: (small[INPUT], rescale(hq, PAPER_SCALE), rescale(frame.mask, PAPER_SCALE), small),
                      TARGET_EDGE: (lq, hq, frame.mask & band, estimates),
                      TARGET_INTERIOR: (lq, hq, frame.mask & ~band, estimates)}
        if frame.hq_mask is not None:
            references[TARGET_TRUSTED] = (lq, hq, trusted_region(frame.hq_mask, hq),
                                          {name: e for name, e in (estimates | floor).items() if name != PREDICTION})
        ious = {}
        if frame.lq_mask is not None:
            ious["mask_iou"] = _iou(frame.lq_mask, frame.mask)
            if truth is not None:
                ious["mask_iou_ground_truth"] = _iou(frame.lq_mask, truth[1])
            references[TARGET_OUTSIDE_LQ_MASK] = (lq, hq, frame.mask & ~frame.lq_mask,
                                                  {name: estimates[name] for name in (INPUT, PREDICTION)})
        if truth is not None:
            depth, true_mask = truth
            filled = {name: np.where(np.isfinite(e), e, lq) for name, e in estimates.items()}
            references |= {GROUND_TRUTH: (lq, depth, frame.mask, estimates),
                           GROUND_TRUTH_FULL: (lq, depth, true_mask, filled)}
        for reference_name, (lq_depth, reference, mask, methods) in references.items():
            pixels = int(compared_pixels(lq_depth, reference, mask).sum())
            for method, estimate in methods.items():
                try:
                    values = frame_metrics(estimate, lq_depth, reference, mask)
                except ValueError as error:
                    raise InputError(f"frame {frame_id}, {method} against the {reference_name}: {error}") from None
                rows.append({"section": section, "frame_id": frame_id, "reference": reference_name, "method": method,
                             "pixels": pixels} | values | (ious if method == DEPLOYED else {}))
    return pd.DataFrame(rows)


def _iou(mask: np.ndarray, reference: np.ndarray) -> float:
    """Intersection over union of two (H,W) bool masks (1 when both are empty)."""
    union = (mask | reference).sum()
    return float((mask & reference).sum() / union) if union else 1.0


def _summary(rows: pd.DataFrame, method: str, bootstrap: BootstrapParams) -> dict[str, Any]:
    """`summarize` with the bootstrap interval of the median L1 (`l1.ci95`)."""
    values = summarize(rows, method)
    values["l1"]["ci95"] = median_ci95(rows.loc[rows["method"] == method, "l1"].to_numpy(), bootstrap.samples,
                                       bootstrap.seed)
    return values


def _with_it_ot(rows: pd.DataFrame, method: str, bootstrap: BootstrapParams) -> dict[str, Any]:
    """A method's summary with its IT/OT (%) and that ratio's bootstrap interval."""
    return _summary(rows, method, bootstrap) | {
        "it_ot_percent": it_ot_percent(rows, method),
        "it_ot_ci95": it_ot_ci95(rows, method, bootstrap.samples, bootstrap.seed)}


def _section(table: pd.DataFrame, checkpoint: str, bootstrap: BootstrapParams, mask: DeployedMask) -> dict[str, Any]:
    """The metrics of one section's frames (see `report`)."""
    methods = [m for m in table["method"].unique() if m not in NOT_BASELINES]
    target = table[table["reference"] == TARGET]
    prediction = _with_it_ot(target, PREDICTION, bootstrap)
    result: dict[str, Any] = {
        "test_frames": sorted(target["frame_id"].unique().tolist()),
        "checkpoint": checkpoint,
        "compared_pixels": int(target.loc[target["method"] == INPUT, "pixels"].sum()),
        "input_target": _summary(target, INPUT, bootstrap),
        "prediction_target": {key: prediction[key] for key in METRICS},
        "it_ot_percent": prediction["it_ot_percent"],
        "it_ot_ci95": prediction["it_ot_ci95"],
        "baselines": {m: _with_it_ot(target, m, bootstrap) for m in methods},
    }
    for reference in (GROUND_TRUTH, GROUND_TRUTH_FULL):
        rows = table[table["reference"] == reference]
        if not rows.empty:
            result[reference] = {
                "input": _summary(rows, INPUT, bootstrap),
                "prediction": _with_it_ot(rows, PREDICTION, bootstrap),
                "baselines": {m: _with_it_ot(rows, m, bootstrap) for m in methods},
            }
            if reference == GROUND_TRUTH_FULL and DEPLOYED in set(rows["method"]):  # edges included: all of it
                result[reference] |= {DEPLOYED: _with_it_ot(rows, DEPLOYED, bootstrap)
                                      | {"vs": _versus(rows, methods, bootstrap)},
                                      "ablations": _ablations(rows, bootstrap)}
    paper = table[table["reference"] == PAPER_PROTOCOL]
    if not paper.empty:
        result[PAPER_PROTOCOL] = {"scale": PAPER_SCALE, "input": _summary(paper, INPUT, bootstrap),
                                  "prediction": _with_it_ot(paper, PREDICTION, bootstrap)}
    present = set(target["method"])
    if TRUTH in present:
        result["target_floor"] = _with_it_ot(target, TRUTH, bootstrap)
    if (table["reference"] == TARGET_EDGE).any():
        result["regions"] = _regions(table, [m for m in (PREDICTION, DEPLOYED, *ABLATIONS, *methods) if m in present])
    trusted = table[table["reference"] == TARGET_TRUSTED]
    if not trusted.empty:
        result[TARGET_TRUSTED] = _trusted(trusted, methods, result["compared_pixels"], bootstrap)
    if DEPLOYED in present:
        result[DEPLOYED] = _deployed(table, bootstrap, mask)
        result["ablations"] = _ablations(target, bootstrap)
        result[DEPLOYED]["vs"] = _versus(target, methods, bootstrap)
    return result


def _ablations(rows: pd.DataFrame, bootstrap: BootstrapParams) -> dict[str, Any]:
    """Each of the `ABLATIONS` scored in `rows`, with its IT/OT."""
    present = set(rows["method"])
    return {a: _with_it_ot(rows, a, bootstrap) for a in ABLATIONS if a in present}


def _versus(rows: pd.DataFrame, methods: list[str], bootstrap: BootstrapParams) -> dict[str, Any]:
    """The deployed chain paired with each baseline of `methods` and each ablation scored in `rows`."""
    present = set(rows["method"])
    return {other: _paired(rows, DEPLOYED, other, bootstrap) for other in (*methods, *ABLATIONS) if other in present}


def _trusted(rows: pd.DataFrame, methods: list[str], evaluated_pixels: int,
             bootstrap: BootstrapParams) -> dict[str, Any]:
    """The methods over the trusted region (rows of `target_trusted`): its pixels (and their
    number against the `evaluated_pixels` of the paper's region), the input, the deployed chain
    with its paired differences, its ablations, the baselines and the floor."""
    present = set(rows["method"])
    pixels = int(rows.loc[rows["method"] == INPUT, "pixels"].sum())
    result: dict[str, Any] = {"compared_pixels": pixels, "pixel_ratio": pixels / max(evaluated_pixels, 1),
                              "input": _summary(rows, INPUT, bootstrap)}
    if DEPLOYED in present:
        result[DEPLOYED] = _with_it_ot(rows, DEPLOYED, bootstrap) | {"vs": _versus(rows, methods, bootstrap)}
    result["ablations"] = _ablations(rows, bootstrap)
    result["baselines"] = {m: _with_it_ot(rows, m, bootstrap) for m in methods}
    if TRUTH in present:
        result["target_floor"] = _with_it_ot(rows, TRUTH, bootstrap)
    return result


def _shares(table: pd.DataFrame, reference: str) -> dict[str, float | None]:
    """The part of the evaluated pixels that `reference` scores: its share of their pixels and of
    the input's squared error on them (both summed over the frames' pixels)."""
    def totals(rows: pd.DataFrame) -> tuple[float, float]:
        inputs = rows[rows["method"] == INPUT]
        return float(inputs["pixels"].sum()), float((inputs["mse"].fillna(0) * inputs["pixels"]).sum())

    (pixels, squared_error), (all_pixels, total) = (totals(table[table["reference"] == name])
                                                    for name in (reference, TARGET))
    return {"input_squared_error_share": squared_error / total if total > 0 else None,
            "pixel_share": pixels / max(all_pixels, 1)}


def _regions(table: pd.DataFrame, methods: list[str]) -> dict[str, Any]:
    """Per region of the evaluated pixels (`edge`: the edge band, `interior`: the rest): its
    share of the pixels and of the input's squared error, and each method's IT/OT there."""
    result = {}
    for name, reference in (("edge", TARGET_EDGE), ("interior", TARGET_INTERIOR)):
        rows = table[table["reference"] == reference]
        result[name] = _shares(table, reference) | {
            "it_ot_percent": {m: it_ot_percent(rows.dropna(subset=["mse"]), m) for m in methods}}
    return result


def _paired(rows: pd.DataFrame, method: str, other: str, bootstrap: BootstrapParams) -> dict[str, Any]:
    """`method` - `other` per frame (MSE mm², L1 mm): the mean over frames and its paired
    bootstrap 95 % interval (frames resampled together); an interval excluding 0 is a difference."""
    result = {}
    for metric in ("mse", "l1"):
        mean, interval = paired_difference_ci95(rows, method, other, metric, bootstrap.samples, bootstrap.seed)
        result |= {f"{metric}_diff_mean": mean, f"{metric}_diff_ci95": interval}
    return result


def _deployed(table: pd.DataFrame, bootstrap: BootstrapParams, mask: DeployedMask) -> dict[str, Any]:
    """The deployed chain on the same pixels as the rest, the mask it uses (`mask`, as `report`),
    the LQ mask's IoU per frame, and for a model that takes it the evaluated pixels that mask
    leaves out (`outside_lq_mask`: their shares, as `_shares`, and the prediction's IT/OT there,
    where the deployed chain keeps the input)."""
    target = table[(table["reference"] == TARGET) & (table["method"] == DEPLOYED)]
    scored = _with_it_ot(table[table["reference"] == TARGET], DEPLOYED, bootstrap)
    result = {"prediction_target": {key: scored[key] for key in METRICS}, "it_ot_percent": scored["it_ot_percent"],
              "it_ot_ci95": scored["it_ot_ci95"], "mask": mask,
              "mask_iou": {"median": float(target["mask_iou"].median()), "mean": float(target["mask_iou"].mean())}}
    truth = table[table["reference"] == GROUND_TRUTH]
    if not truth.empty:
        ious = truth.loc[truth["method"] == DEPLOYED, "mask_iou_ground_truth"]
        result["mask_iou_ground_truth"] = {"median": float(ious.median()), "mean": float(ious.mean())}
        result[GROUND_TRUTH] = _with_it_ot(truth, DEPLOYED, bootstrap)
    outside = table[table["reference"] == TARGET_OUTSIDE_LQ_MASK]
    if mask == "lq" and not outside.empty:
        left_out = outside.dropna(subset=["mse"])  # the frames with such pixels: maybe none
        result["outside_lq_mask"] = _shares(table, TARGET_OUTSIDE_LQ_MASK) | {
            "prediction_it_ot_percent": it_ot_percent(left_out, PREDICTION) if not left_out.empty else None}
    return result


def deployed_mask(hyperparameters: dict[str, Any]) -> DeployedMask:
    """What the LQ-only mask does in the deployed chain of a model trained with `hyperparameters`
    (model.json's; an older one's lack the keys): `DeployedMask`."""
    if hyperparameters.get("mask_channel", True):
        return "lq"
    return "box" if hyperparameters.get("refine_channels", 0) else "none"


def report(table: pd.DataFrame, checkpoint: str, bootstrap: BootstrapParams, mask: DeployedMask = "lq"
           ) -> dict[str, Any]:
    """metrics.json: over the test split, the metric maps ({metric: {median, mean}}, the median L1
    with its bootstrap `ci95`) of the input and prediction against the target, of each baseline
    (with its IT/OT and `it_ot_ci95`), the model's IT/OT (%) and its interval, and the same
    against the simulated ground truth (`ground_truth`, and `ground_truth_full_mask` over the
    whole true object mask) when measured; under `unseen` the same for the test_unseen frames.
    `mask`: what the LQ-only mask does in the deployed chain (`deployed_mask`)."""
    result = _section(table[table["section"] == TEST], checkpoint, bootstrap, mask)
    unseen = table[table["section"] == TEST_UNSEEN]
    if not unseen.empty:
        result["unseen"] = _section(unseen, checkpoint, bootstrap, mask)
    return result


#: what `headline` calls a method of `methods` where its own name would not do
HEADLINE_NAMES = {DEPLOYED: "deployed (LQ only)", "target_floor": "truth (the floor)"}


def headline(metrics: dict[str, Any]) -> str:
    """Tables of the median metrics (mm; MSE mm², its mean too) and IT/OT of each method, against
    the HQ depth (with the deployed chain's ablations and the truth's floor when there) and (when
    measured) the ground truth, for the test split and (when there) the unseen objects; the
    median L1 and IT/OT with their 95 % intervals; the edge band's share and IT/OT; the deployed
    chain's paired differences."""
    lines = []
    for name, section in (("test", metrics), ("unseen objects", metrics.get("unseen"))):
        if section is None:
            continue
        lines.append(f"{name}: {len(section['test_frames'])} frames, {section['compared_pixels']} object pixels")
        deployed = section.get(DEPLOYED)
        tables = [(title, {HEADLINE_NAMES.get(method, method.rpartition("/")[2]): figures
                           for method, figures in metrics_layout.methods(section, reference).items()})
                  for reference, title in ((TARGET, "vs HQ depth"), (TARGET_TRUSTED, "vs HQ, trusted region"),
                                           (GROUND_TRUTH, "vs ground truth"),
                                           (GROUND_TRUTH_FULL, "vs truth, full mask"))
                  if reference == TARGET or reference in section]
        if deployed is not None:
            lines.append(f"  LQ-only mask IoU: {deployed['mask_iou']['mean']:.3f} mean vs the HQ-derived mask"
                         + (f", {deployed['mask_iou_ground_truth']['mean']:.3f} vs the true mask"
                            if "mask_iou_ground_truth" in deployed else "")
                         + {"none": "; the deployed model takes no mask",
                            "box": "; the deployed model takes no mask and denoises its bounding box"}.get(
                             deployed.get("mask"), ""))
            outside = deployed.get("outside_lq_mask")
            if outside is not None:  # its IT/OT is None where nothing is left out or the input has no error
                line = f"  the LQ-only mask leaves out {outside['pixel_share']:.1%} of the pixels"
                if outside["prediction_it_ot_percent"] is not None:
                    line += (f", {outside['input_squared_error_share']:.1%} of the input's squared error (kept by "
                             f"the deployed chain; the paper's chain leaves {outside['prediction_it_ot_percent']:.1f}"
                             " % of it)")
                lines.append(line)
        for title, table in tables:
            lines.append(f"  {'median ' + title:<26}" + "".join(f"{n:>10}" for n in (*METRICS, "mean mse", "IT/OT %"))
                         + f"{'L1 95 % CI':>16}{'IT/OT 95 % CI':>16}")
            for method, values in table.items():
                cells = [values[n]["median"] for n in METRICS] + [values["mse"]["mean"], values.get("it_ot_percent")]
                intervals = [values["l1"].get("ci95"), values.get("it_ot_ci95")]
                lines.append(f"  {method:<26}" + "".join(f"{'-':>10}" if c is None else f"{c:>10.2f}" for c in cells)
                             + "".join(f"{'-':>16}" if i is None else f"{f'{i[0]:.2f}-{i[1]:.2f}':>16}"
                                       for i in intervals))
        if PAPER_PROTOCOL in section:
            paper = section[PAPER_PROTOCOL]
            lines.append(f"  the paper's protocol (all at {paper['scale']}): input MSE "
                         f"{paper['input']['mse']['mean']:.2f} mm² (mean) -> prediction "
                         f"{paper['prediction']['mse']['mean']:.2f}, IT/OT "
                         f"{paper['prediction']['it_ot_percent']:.1f} % "
                         "[the paper: 261.17 -> 103.74, 39.72 %]")
        for region, values in section.get("regions", {}).items():
            share = values["input_squared_error_share"]
            lines.append(f"  {region}: {values['pixel_share']:.1%} of the pixels, "
                         + (f"{share:.1%} of the input's squared error; " if share is not None else "")
                         + "IT/OT " + ", ".join(f"{m} {v:.1f} %" for m, v in values["it_ot_percent"].items()
                                                if v is not None))
        for other, values in (deployed or {}).get("vs", {}).items():
            interval = values["mse_diff_ci95"]
            if interval is not None:
                lines.append(f"  deployed - {other}: MSE {values['mse_diff_mean']:+.2f} mm² "
                             f"[{interval[0]:+.2f}, {interval[1]:+.2f}], L1 {values['l1_diff_mean']:+.2f} mm "
                             f"[{values['l1_diff_ci95'][0]:+.2f}, {values['l1_diff_ci95'][1]:+.2f}]")
    return "\n".join(lines)
