"""The evaluation metrics on hand-made arrays with known answers."""

import math

import numpy as np
import pandas as pd
import pytest

from depth_denoise.evaluation import frame_metrics, it_ot_percent, summarize
from depth_denoise.evaluation.score import BootstrapParams, headline, report

TARGET = np.full((2, 3), 500.0, dtype=np.float32)
INPUT = TARGET + np.array([[0, 5, 10], [15, 20, 30]], dtype=np.float32)  # two pixels in each bin
ESTIMATE = TARGET + np.array([[1, -1, 2], [-2, 3, -3]], dtype=np.float32)
MASK = np.ones((2, 3), dtype=bool)


def test_each_metric_over_the_bins_chosen_by_the_input_error():
    values = frame_metrics(ESTIMATE, INPUT, TARGET, MASK)
    assert values["l1"] == pytest.approx(2.0)
    assert (values["l1_0_10"], values["l1_10_20"], values["l1_20_inf"]) == pytest.approx((1.0, 2.0, 3.0))
    assert values["mse"] == pytest.approx(28 / 6) and values["rmse"] == pytest.approx(math.sqrt(28 / 6))
    on_input = frame_metrics(INPUT, INPUT, TARGET, MASK)
    assert on_input["l1"] == pytest.approx(80 / 6) and on_input["l1_20_inf"] == pytest.approx(25.0)


def test_pixels_without_input_target_or_mask_are_left_out():
    lq, target, mask = INPUT.copy(), TARGET.copy(), MASK.copy()
    lq[1, 2], target[1, 1], mask[0, 0] = np.nan, np.nan, False  # the [20, inf) bin loses both pixels
    estimate = ESTIMATE.copy()
    estimate[1, 2] = estimate[0, 0] = np.nan  # missing where nothing is compared: fine
    values = frame_metrics(estimate, lq, target, mask)
    assert values["l1"] == pytest.approx((1 + 2 + 2) / 3)
    assert values["l1_0_10"] == pytest.approx(1.0) and math.isnan(values["l1_20_inf"])


def test_an_empty_mask_gives_nan_and_a_missing_estimate_is_an_error():
    assert all(math.isnan(v) for v in frame_metrics(ESTIMATE, INPUT, TARGET, np.zeros_like(MASK)).values())
    estimate = ESTIMATE.copy()
    estimate[0, 1] = np.nan
    with pytest.raises(ValueError, match="lacks depth at 1 of the 6 compared pixels"):
        frame_metrics(estimate, INPUT, TARGET, MASK)


def table() -> pd.DataFrame:
    rows = []
    for frame, (input_l1, model_l1, input_mse, model_mse) in enumerate([(10, 4, 200, 40), (20, 6, 400, 120),
                                                                        (30, np.nan, 300, 140)]):
        rows += [{"section": "test", "frame_id": f"{frame:05d}", "reference": "target", "method": "input",
                  "pixels": 10, "l1": input_l1, "mse": input_mse},
                 {"section": "test", "frame_id": f"{frame:05d}", "reference": "target", "method": "prediction",
                  "pixels": 10, "l1": model_l1, "mse": model_mse}]
    frame = pd.DataFrame(rows)
    for metric in ("l1_0_10", "l1_10_20", "l1_20_inf", "rmse"):
        frame[metric] = np.nan
    return frame


def test_summaries_skip_nan_and_it_ot_is_the_ratio_of_mean_squared_errors():
    summary = summarize(table(), "prediction")
    assert summary["l1"] == {"median": 5.0, "mean": 5.0}
    assert summary["mse"] == {"median": 120.0, "mean": pytest.approx(100.0)}
    assert summary["rmse"] == {"median": None, "mean": None}
    assert it_ot_percent(table(), "prediction") == pytest.approx(100 * 100 / 300)
    with pytest.raises(ValueError, match="no frames of method 'bilateral'"):
        summarize(table(), "bilateral")


def test_the_report_has_the_fixed_keys_and_a_headline():
    frames = table()
    frames = pd.concat([frames, frames.assign(method=frames["method"].replace({"prediction": "bilateral"}))
                        .query("method == 'bilateral'")])
    unseen = frames.assign(section="test_unseen", frame_id="unseen_" + frames["frame_id"])
    metrics = report(pd.concat([frames, unseen]), "best.ckpt", BootstrapParams(samples=500, seed=0))
    assert metrics["test_frames"] == ["00000", "00001", "00002"] and metrics["compared_pixels"] == 30
    assert set(metrics["baselines"]) == {"bilateral"} and "ground_truth" not in metrics
    assert metrics["baselines"]["bilateral"]["it_ot_percent"] == pytest.approx(metrics["it_ot_percent"])
    assert metrics["unseen"]["test_frames"] == ["unseen_00000", "unseen_00001", "unseen_00002"]
    low, high = metrics["prediction_target"]["l1"]["ci95"]
    assert 4.0 <= low <= 5.0 <= high <= 6.0  # the median of 4 and 6, resampled
    low, high = metrics["it_ot_ci95"]
    assert low <= metrics["it_ot_percent"] <= high
    again = report(pd.concat([frames, unseen]), "best.ckpt", BootstrapParams(samples=500, seed=0))
    assert again["it_ot_ci95"] == metrics["it_ot_ci95"]  # seeded
    lines = headline(metrics).splitlines()
    assert lines[0].startswith("test: 3 frames") and any(line.startswith("unseen objects") for line in lines)
    assert [line.split()[0] for line in lines[2:5]] == ["input", "prediction", "bilateral"]
    assert lines[3].split()[1] == "5.00" and lines[2].split()[8] == "-"  # the input has no IT/OT ...
    assert lines[2].split()[7] == "300.00"  # ... and its mean MSE is beside the median


def test_a_paired_difference_of_a_method_with_itself_is_zero_and_a_shift_is_its_size():
    from depth_denoise.evaluation.metrics import paired_difference_ci95

    rng = np.random.default_rng(0)
    mse = rng.uniform(10, 100, 12)
    table = pd.DataFrame({"frame_id": [f"{k}" for k in range(12)] * 2, "method": ["a"] * 12 + ["b"] * 12,
                          "mse": np.concatenate([mse, mse + 3.0])})
    assert paired_difference_ci95(table, "a", "a", "mse", 200, 0) == (0.0, [0.0, 0.0])
    mean, (low, high) = paired_difference_ci95(table, "b", "a", "mse", 200, 0)
    assert mean == pytest.approx(3.0) and low == pytest.approx(3.0) and high == pytest.approx(3.0)
    noisy = table.assign(mse=np.concatenate([mse, mse + 3.0 + rng.normal(0, 2, 12)]))
    mean, (low, high) = paired_difference_ci95(noisy, "b", "a", "mse", 500, 0)
    assert low < mean < high and low > 0  # far from 0 against frame-to-frame spreads of 10-100
