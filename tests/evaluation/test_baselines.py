"""The baselines change depth, keep its shape and units, and keep missing depth honest."""

import numpy as np
import pytest

from depth_denoise.evaluation import RealSenseChain, baselines, bilateral
from depth_denoise.geometry import Camera

CAMERA = Camera(width=160, height=120, fx=140.0, fy=140.0, cx=80.0, cy=60.0)


def noisy_plane(seed: int = 0) -> np.ndarray:
    """(120,160) depth of a tilted plane around 600 mm with 2 mm noise and a hole."""
    rng = np.random.default_rng(seed)
    u = np.arange(CAMERA.width)[None, :]
    depth = (600.0 + 0.2 * (u - 80) + rng.normal(0.0, 2.0, CAMERA.shape)).astype(np.float32)
    depth[50:54, 70:74] = np.nan
    return depth


def plane_error(depth: np.ndarray, rows: slice = slice(10, 40)) -> float:
    u = np.arange(CAMERA.width)[None, :]
    return float(np.nanmean(np.abs(depth - (600.0 + 0.2 * (u - 80)))[rows]))


def test_bilateral_smooths_the_plane_keeps_units_and_holes():
    depth = noisy_plane()
    out = bilateral(depth, diameter_px=9, sigma_depth_mm=10.0, sigma_space_px=3.0)
    assert out.shape == depth.shape and out.dtype == np.float32
    assert plane_error(out) < 0.6 * plane_error(depth)  # closer to the true plane, in mm
    assert np.isnan(out[50:54, 70:74]).all() and np.isfinite(out[:40]).all()


def test_bilateral_keeps_a_depth_step_sharp():
    depth = np.full(CAMERA.shape, 600.0, dtype=np.float32)
    depth[:, 80:] = 700.0
    out = bilateral(depth, diameter_px=9, sigma_depth_mm=10.0, sigma_space_px=3.0)
    np.testing.assert_allclose(out[:, 79], 600.0, atol=0.01)
    np.testing.assert_allclose(out[:, 80], 700.0, atol=0.01)


def test_the_realsense_chain_smooths_fills_holes_and_keeps_units():
    chain = RealSenseChain(CAMERA, stereo_baseline_mm=50.0, spatial={"filter_magnitude": 2,
                           "filter_smooth_alpha": 0.5, "filter_smooth_delta": 20}, hole_filling=1)
    depth = noisy_plane()
    try:
        out = chain(depth)
        again = chain(noisy_plane(seed=1))  # a second frame through the same software sensor
    finally:
        chain.close()
    assert out.shape == depth.shape and out.dtype == np.float32 and again.shape == depth.shape
    assert plane_error(out) < 0.8 * plane_error(depth)
    assert np.isfinite(out[50:54, 70:74]).all() and abs(np.nanmean(out[50:54, 70:74]) - 600.0) < 10.0
    assert abs(float(np.nanmean(out - depth))) < 0.5  # still mm, no offset


def test_bad_baseline_parameters_are_named():
    with pytest.raises(ValueError, match="evaluate.baselines: unknown baseline"):
        baselines(CAMERA, {"median": {}})
    with pytest.raises(ValueError, match="'magnitude' is not an option"):
        baselines(CAMERA, {"realsense": {"stereo_baseline_mm": 50.0, "spatial": {"magnitude": 2},
                                         "hole_filling": 1}})
    with pytest.raises(ValueError, match=r"a \(10, 10\) depth frame"):
        baselines(CAMERA, {"realsense": {"stereo_baseline_mm": 50.0, "spatial": {}, "hole_filling": 1}})[
            "realsense"](np.ones((10, 10), np.float32))
