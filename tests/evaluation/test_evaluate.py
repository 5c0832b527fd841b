"""The ground truth is found for the frames' (possibly cropped) view, or left out for real data."""

import numpy as np
import pytest

from depth_denoise.evaluation.score import ground_truth_views
from depth_denoise.files import save_npz_atomic
from depth_denoise.frames import NpzFolder
from depth_denoise.geometry import Camera

FULL = Camera(width=12, height=10, fx=10.0, fy=10.0, cx=6.0, cy=5.0)


def test_the_ground_truth_is_cropped_like_the_frames_and_absent_for_real_captures(tmp_path):
    depth = np.arange(120, dtype=np.float32).reshape(10, 12)
    mask = depth > 60
    save_npz_atomic(tmp_path / "00001.npz", {"lq_depth": depth, "mask": mask})
    truth = NpzFolder(tmp_path)
    cropped = FULL.cropped((2, 3, 8, 6))
    cropped_depth, cropped_mask = ground_truth_views(truth, ["00001"], FULL, cropped)("00001")
    np.testing.assert_array_equal(cropped_depth, depth[3:9, 2:10])
    np.testing.assert_array_equal(cropped_mask, mask[3:9, 2:10])
    np.testing.assert_array_equal(ground_truth_views(truth, ["00001"], FULL, FULL)("00001")[0], depth)
    assert ground_truth_views(truth, ["00001", "00002"], FULL, FULL) is None  # frames it does not cover
    assert ground_truth_views(NpzFolder(tmp_path / "none"), ["00001"], None, FULL) is None
    with pytest.raises(ValueError, match="does not hold the"):
        ground_truth_views(truth, ["00001"], FULL, FULL.cropped((2, 3, 8, 6)).scaled(2.0))("00001")


def _scored_store(tmp_path, lq_offset_mm: float):
    """A one-frame masked store (a box on a table, the HQ depth the truth, the LQ depth
    `lq_offset_mm` off), a prediction folder holding the LQ depth as the only method, and the
    evaluation's per-frame table with the truth as ground truth."""
    from depth_denoise.evaluation.score import measure
    from depth_denoise.frames import Frame, FrameStream, write_frame_store
    from tests.scenes import CAMERA, box, render

    frame, labels = render([box((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))])
    mask = labels == 1
    frame = Frame(lq_rgb=frame.lq_rgb, lq_depth=frame.hq_depth + np.float32(lq_offset_mm), hq_rgb=frame.hq_rgb,
                  hq_depth=frame.hq_depth, mask=mask)
    write_frame_store(tmp_path / "masked.zarr", FrameStream(["a"], CAMERA, np.eye(4), iter([frame]), with_mask=True))
    save_npz_atomic(tmp_path / "predictions" / "a.npz", {"prediction": frame.lq_depth})
    from depth_denoise.frames import FrameStore

    truth = {"a": (frame.hq_depth, mask)}
    return measure(FrameStore(tmp_path / "masked.zarr"), {"test": ["a"]}, NpzFolder(tmp_path / "predictions"),
                   truth.__getitem__)


def test_the_floor_is_zero_when_the_target_is_the_truth(tmp_path):
    from depth_denoise.evaluation.score import BootstrapParams, report

    table = _scored_store(tmp_path, lq_offset_mm=5.0)
    metrics = report(table, "best.ckpt", BootstrapParams(samples=50, seed=0))
    floor = metrics["target_floor"]
    assert floor["mse"]["mean"] == 0 and floor["l1"]["median"] == 0 and floor["it_ot_percent"] == 0
    assert metrics["input_target"]["mse"]["mean"] == pytest.approx(25.0, abs=1e-3)  # the 5 mm offset
    regions = metrics["regions"]  # the box's border and its depth edges, and the rest
    assert regions["edge"]["pixel_share"] + regions["interior"]["pixel_share"] == pytest.approx(1.0)
    assert 0 < regions["edge"]["pixel_share"] < 1


def test_a_report_of_an_older_metrics_file_names_the_sections_it_lacks(tmp_path):
    import json

    from depth_denoise.evaluation.report import report_text
    from depth_denoise.evaluation.score import BootstrapParams, report

    metrics = report(_scored_store(tmp_path, lq_offset_mm=5.0), "best.ckpt", BootstrapParams(samples=50, seed=0))
    reporting = tmp_path / "reporting"
    reporting.mkdir()
    (reporting / "metrics.json").write_text(json.dumps(metrics))
    assert "has no ablations" in report_text(reporting)  # no deployed chain here: no ablations
    old = {key: value for key, value in metrics.items() if key not in ("regions", "target_floor")}
    (reporting / "metrics.json").write_text(json.dumps(old))
    text = report_text(reporting)
    assert "input" in text and "has no ablations, regions (written by an older version" in text


def test_the_evaluated_pixels_the_lq_mask_leaves_out_hold_the_deployed_chains_remaining_error(tmp_path):
    """The LQ-only mask covers the box's left half; the paper's chain and the deployed chain inside
    its mask are exact, the deployed chain keeps the input (5 mm off) outside it: all its error
    lies there, as the `outside_lq_mask` shares say."""
    from depth_denoise.evaluation.score import BootstrapParams, headline, measure, report
    from depth_denoise.frames import Frame, FrameStore, FrameStream, write_frame_store
    from tests.scenes import CAMERA, box, render

    rendered, labels = render([box((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))])
    mask = labels == 1
    lq = rendered.hq_depth + np.float32(5.0)

    def scored(lq_mask: np.ndarray, folder) -> dict:
        frame = Frame(lq_rgb=rendered.lq_rgb, lq_depth=lq, hq_rgb=rendered.hq_rgb, hq_depth=rendered.hq_depth,
                      mask=mask, lq_mask=lq_mask)
        write_frame_store(folder / "masked.zarr", FrameStream(["a"], CAMERA, np.eye(4), iter([frame]), with_mask=True,
                                                              with_lq_mask=True))
        save_npz_atomic(folder / "predictions" / "a.npz", {"prediction": rendered.hq_depth,
                                                           "deployed": np.where(lq_mask, rendered.hq_depth, lq)})
        table = measure(FrameStore(folder / "masked.zarr"), {"test": ["a"]}, NpzFolder(folder / "predictions"), None)
        return report(table, "best.ckpt", BootstrapParams(samples=50, seed=0))

    columns = np.nonzero(mask.any(axis=0))[0]
    lq_mask = mask.copy()
    lq_mask[:, (columns[0] + columns[-1]) // 2:] = False
    metrics = scored(lq_mask, tmp_path / "half")
    outside = metrics["deployed"]["outside_lq_mask"]
    left_out = (mask & ~lq_mask).sum() / mask.sum()
    assert 0.3 < left_out < 0.7
    assert outside["pixel_share"] == pytest.approx(left_out)
    assert outside["input_squared_error_share"] == pytest.approx(left_out, rel=1e-4)  # the same 5 mm everywhere
    assert metrics["deployed"]["it_ot_percent"] == pytest.approx(100 * left_out, rel=1e-4)
    assert outside["prediction_it_ot_percent"] == 0
    assert f"the LQ-only mask leaves out {left_out:.1%} of the pixels" in headline(metrics)

    whole = scored(mask, tmp_path / "whole")  # a mask that leaves nothing out
    assert whole["deployed"]["outside_lq_mask"] == {"input_squared_error_share": 0.0, "pixel_share": 0.0,
                                                    "prediction_it_ot_percent": None}
    assert whole["deployed"]["it_ot_percent"] == 0
    assert "the LQ-only mask leaves out 0.0% of the pixels\n" in headline(whole)
