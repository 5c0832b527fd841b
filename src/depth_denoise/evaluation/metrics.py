"""The paper's evaluation metrics: per frame, over object pixels, and summarised over frames."""

from __future__ import annotations

import numpy as np
import pandas as pd

from depth_denoise.errors import InputError

#: L1 restricted to pixels whose input error |input − reference| lies in [low, high) mm
ERROR_BINS_MM = {"l1_0_10": (0.0, 10.0), "l1_10_20": (10.0, 20.0), "l1_20_inf": (20.0, np.inf)}
METRICS = ("l1", *ERROR_BINS_MM, "mse", "rmse")


def compared_pixels(lq_depth: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(H,W) bool: object pixels where both the input and the reference have depth."""
    return mask & np.isfinite(lq_depth) & np.isfinite(reference)


def frame_metrics(estimate: np.ndarray, lq_depth: np.ndarray, reference: np.ndarray,
                  mask: np.ndarray) -> dict[str, float]:
    """Metrics of one (H,W) depth estimate (mm) against the reference, over the compared pixels,
    the bins chosen by the input's (LQ depth's) error: L1 (mm), binned L1, MSE (mm²), RMSE (mm).
    A metric over no pixels is NaN; an estimate missing a compared pixel is an error."""
    pixels = compared_pixels(lq_depth, reference, mask)
    if not np.isfinite(estimate[pixels]).all():
        raise InputError(f"the estimate lacks depth at {int((~np.isfinite(estimate[pixels])).sum())} of the "
                         f"{int(pixels.sum())} compared pixels (where the input and the reference have depth)")
    error = np.abs(estimate[pixels] - reference[pixels]).astype(np.float64)
    input_error = np.abs(lq_depth[pixels] - reference[pixels])
    values = {"l1": _mean(error)}
    for name, (low, high) in ERROR_BINS_MM.items():
        values[name] = _mean(error[(input_error >= low) & (input_error < high)])
    values["mse"] = _mean(error**2)
    values["rmse"] = float(np.sqrt(values["mse"]))
    return values


def _mean(values: np.ndarray) -> float:
    return float(values.mean()) if values.size else float("nan")


def summarize(table: pd.DataFrame, method: str) -> dict[str, dict[str, float | None]]:
    """{metric: {median, mean}} over the frames of `method` in a table with one row per frame
    and method (columns `method` and the METRICS); NaNs are skipped, None when all are NaN."""
    rows = _rows(table, method)
    return {metric: {"median": _finite(rows[metric].median()), "mean": _finite(rows[metric].mean())}
            for metric in METRICS}


def it_ot_percent(table: pd.DataFrame, method: str, input_method: str = "input") -> float | None:
    """100 · mean MSE(method) / mean MSE(input) over the table's frames: the share of the input's
    squared error that is left (the paper's IT/OT); None without input error."""
    base = _rows(table, input_method)["mse"].mean()
    return _finite(100.0 * _rows(table, method)["mse"].mean() / base) if base > 0 else None


def _rows(table: pd.DataFrame, method: str) -> pd.DataFrame:
    rows = table[table["method"] == method]
    if rows.empty:
        raise InputError(f"no frames of method {method!r} in the metrics table")
    return rows


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def median_ci95(values: np.ndarray, samples: int, seed: int) -> list[float] | None:
    """The bootstrap 95 % interval [lo, hi] of the median of per-frame `values` (NaNs skipped),
    from `samples` resamples of the frames drawn with `seed`; None without values."""
    values = values[np.isfinite(values)]
    if not values.size:
        return None
    draws = np.random.default_rng(seed).integers(0, values.size, (samples, values.size))
    return _interval(np.median(values[draws], axis=1))


def it_ot_ci95(table: pd.DataFrame, method: str, samples: int, seed: int,
               input_method: str = "input") -> list[float] | None:
    """The bootstrap 95 % interval of `it_ot_percent`: frames resampled with `seed`, the method's
    and the input's MSE of a frame kept together."""
    both = _rows(table, method)[["frame_id", "mse"]].merge(_rows(table, input_method)[["frame_id", "mse"]],
                                                             on="frame_id", suffixes=("", "_input")).dropna()
    if both.empty:
        return None
    draws = np.random.default_rng(seed).integers(0, len(both), (samples, len(both)))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = 100.0 * both["mse"].to_numpy()[draws].mean(axis=1) / both["mse_input"].to_numpy()[draws].mean(axis=1)
    return _interval(ratios[np.isfinite(ratios)])


def paired_difference_ci95(table: pd.DataFrame, method: str, other: str, metric: str, samples: int,
                           seed: int) -> tuple[float | None, list[float] | None]:
    """The mean over frames of `metric`(method) - `metric`(other) on the same frames, and the
    bootstrap 95 % interval of that mean (frames resampled with `seed`, each frame's two values
    kept together); (None, None) without a frame both have."""
    both = _rows(table, method)[["frame_id", metric]].merge(_rows(table, other)[["frame_id", metric]],
                                                              on="frame_id", suffixes=("", "_other")).dropna()
    if both.empty:
        return None, None
    difference = both[metric].to_numpy() - both[f"{metric}_other"].to_numpy()
    draws = np.random.default_rng(seed).integers(0, len(difference), (samples, len(difference)))
    return float(difference.mean()), _interval(difference[draws].mean(axis=1))


def _interval(estimates: np.ndarray) -> list[float] | None:
    return [float(x) for x in np.percentile(estimates, [2.5, 97.5])] if estimates.size else None
