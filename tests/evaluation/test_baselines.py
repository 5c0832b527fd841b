"""The baselines change depth, keep its shape and units, and keep missing depth honest."""

import numpy as np
import pytest

from depth_denoise.evaluation import RealSenseChain, baselines, bilateral
from depth_denoise.frames import Frame
from depth_denoise.geometry import Camera, DepthStream, translation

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
    with pytest.raises(ValueError, match=r"realsense_native.spatial.filter_smooth_delta: 100 is outside "
                                         r"librealsense's range \[1, 50\]"):
        baselines(CAMERA, {"realsense_native": {**CHAIN, "spatial": {"filter_smooth_delta": 100}}}, NATIVE)
    with pytest.raises(ValueError, match="'magnitude' is not an option"):
        baselines(CAMERA, {"realsense": {"stereo_baseline_mm": 50.0, "spatial": {"magnitude": 2},
                                         "hole_filling": 1}})
    with pytest.raises(ValueError, match=r"a \(10, 10\) depth frame"):
        baselines(CAMERA, {"realsense": {"stereo_baseline_mm": 50.0, "spatial": {}, "hole_filling": 1}})[
            "realsense"](frame_of(np.ones((10, 10), np.float32)))


CHAIN = {"stereo_baseline_mm": 50.0, "spatial": {"filter_magnitude": 2, "filter_smooth_alpha": 0.5,
                                                 "filter_smooth_delta": 20}, "hole_filling": 1}
NATIVE = DepthStream(Camera(width=200, height=150, fx=175.0, fy=175.0, cx=100.0, cy=75.0),
                     translation(np.array([0.015, 0.0, 0.0])))  # the depth imager 15 mm beside the color camera


def frame_of(depth: np.ndarray, native: np.ndarray | None = None) -> Frame:
    rgb = np.zeros((*depth.shape, 3), np.uint8)
    return Frame(lq_rgb=rgb, lq_depth=depth, hq_rgb=rgb, hq_depth=depth, lq_depth_native=native)


def test_the_native_chain_filters_the_depth_streams_frame_then_registers_it_to_color(caplog):
    """A 600 mm plane seen by a depth imager of another size and pose: the chain filters its own
    frame and registers the result into the color view, closer to the plane than the frame was."""
    rng = np.random.default_rng(0)
    native = (600.0 + rng.normal(0.0, 2.0, NATIVE.camera.shape)).astype(np.float32)
    methods = baselines(CAMERA, {"realsense_native": CHAIN}, NATIVE)
    try:
        out = methods_out = methods["realsense_native"](frame_of(np.full(CAMERA.shape, np.nan, np.float32), native))
    finally:
        methods["realsense_native"].close()
    registered = NATIVE.registered(native, CAMERA)
    inside = np.isfinite(registered)
    assert out.shape == CAMERA.shape and inside.mean() > 0.9 and (np.isfinite(out) == inside).all()
    assert np.abs(out - 600.0)[inside].mean() < 0.8 * np.abs(registered - 600.0)[inside].mean()
    # where the filtered frame, registered, leaves a pixel empty that the input fills (here the strip
    # the imager does not see beside the color camera), the input's depth stands in
    frame = frame_of(np.full(CAMERA.shape, 600.0, np.float32), native)
    methods = baselines(CAMERA, {"realsense_native": CHAIN}, NATIVE)
    try:
        out = methods["realsense_native"](frame)
    finally:
        methods["realsense_native"].close()
    assert (out[~inside] == 600.0).all() and (out[inside] == methods_out[inside]).all()
    with caplog.at_level("WARNING"):
        assert baselines(CAMERA, {"realsense_native": CHAIN}, None) == {}  # frames without native depth
    assert "realsense_native left out: the frames carry no native LQ depth" in caplog.text
