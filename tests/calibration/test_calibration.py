import copy

import numpy as np
import pytest

from depth_denoise.calibration import CalibrationParams, calibrate
from depth_denoise.calibration.extrinsic import corner_points, refine_icp
from depth_denoise.frames import RawPair, load_raw_pair, save_raw_pair
from depth_denoise.geometry import Camera, rotation_angle_deg
from depth_denoise.rig.simulated import SimulatedRig
from tests.helpers import made_once, parameters, with_small_imagers


@pytest.fixture(scope="session")
def rendered(tmp_path_factory):
    """Ten calibration captures of the simulated rig at conf/base resolution, the D435's IR pair
    at a third of its size (SMALL_IMAGERS: a ninth of the matching's time), rendered once per run
    (saved for the other test workers)."""
    simulate = with_small_imagers({**parameters("simulate"), "resolution_scale": 0.25})
    dataset = parameters("dataset")
    rig = SimulatedRig.from_params(simulate, parameters("rig"), dataset["calibration"]["board"])
    with made_once(tmp_path_factory, "calibration_captures") as (folder, make):
        if make:
            folder.mkdir()
            for k, frame_id in enumerate(rig.calibration_ids):
                save_raw_pair(folder / f"{frame_id}.npz", rig.render_calibration(k))
    captures = [(frame_id, load_raw_pair(folder / f"{frame_id}.npz")) for frame_id in rig.calibration_ids]
    return rig, captures, dataset["calibration"]


def calibrate_with(captures, rig, params: dict, **changes):
    """`calibrate` with the `dataset.calibration` parameters `params` changed by `changes`."""
    return calibrate(captures, rig.lq, rig.hq, CalibrationParams.from_params({**params, **changes}))


def errors(rig: SimulatedRig, T: np.ndarray) -> tuple[float, float]:
    E = np.linalg.inv(rig.T_lq_from_hq) @ T
    return rotation_angle_deg(E[:3, :3]), float(np.linalg.norm(E[:3, 3]) * 1000)


@pytest.mark.slow(seconds=10)
def test_board_pose_meets_the_bar_on_ten_rendered_captures(rendered):
    rig, captures, params = rendered
    assert len(captures) == 10
    result = calibrate_with(captures, rig, params, method="board_pose")
    rotation, translation = errors(rig, result.T_lq_from_hq)
    assert rotation <= 0.1 and translation <= 1.0
    assert result.num_frames == 10 and result.reprojection_rmse_px < 0.5
    assert set(result.per_frame_rmse_mm) == {frame_id for frame_id, _ in captures}


def test_depth_points_carries_the_lq_depths_bias_into_the_extrinsic(rendered):
    """The default unit reads 1.5 % near: at the board's 0.55-0.85 m, 8-13 mm that the paper's
    method, fitting the corners' depths, puts into the translation; board_pose does not."""
    rig, captures, params = rendered
    result = calibrate_with(captures, rig, params, method="depth_points")
    rotation, translation = errors(rig, result.T_lq_from_hq)
    assert rotation < 0.5 and 5.0 < translation < 20.0
    assert result.rmse_mm < params["inlier_threshold_mm"] and result.num_points > 100


def test_icp_is_kept_only_when_it_lowers_the_corner_residual(rendered):
    rig, captures, params = rendered
    plain = calibrate_with(captures, rig, params)
    with_icp = calibrate_with(captures, rig, params, **{"icp": {**params["icp"], "enabled": True}})
    icp = with_icp.icp
    assert icp["enabled"] and icp["accepted"] == (icp["rmse_after_mm"] < icp["rmse_before_mm"])
    assert plain.icp == {"enabled": False}
    if not icp["accepted"]:
        np.testing.assert_array_equal(with_icp.T_lq_from_hq, plain.T_lq_from_hq)
    else:
        assert not np.array_equal(with_icp.T_lq_from_hq, plain.T_lq_from_hq)


def test_icp_pulls_a_perturbed_extrinsic_sideways_towards_the_truth(rendered):
    """Sideways: along the optical axis ICP follows the LQ depth, which the default unit reads
    1.5 % near."""
    rig, captures, params = rendered
    start = rig.T_lq_from_hq.copy()
    start[:3, 3] += [0.01, -0.005, 0.0]
    refined = refine_icp(start, [pair for _, pair in captures], rig.lq, rig.hq,
                         CalibrationParams.from_params(params).icp)

    def sideways_mm(T: np.ndarray) -> float:
        return float(np.linalg.norm((T[:3, 3] - rig.T_lq_from_hq[:3, 3])[:2]) * 1000)

    assert sideways_mm(refined) < sideways_mm(start)


def test_captures_without_enough_corners_are_skipped_and_none_usable_is_an_error(rendered):
    rig, captures, params = rendered
    blank = copy.copy(captures[0][1])
    blank = RawPair(lq_rgb=np.zeros_like(blank.lq_rgb), lq_depth=blank.lq_depth, hq_rgb=blank.hq_rgb,
                    hq_depth=blank.hq_depth)
    result = calibrate_with([("blank", blank), *captures[:3]], rig, params)
    assert "blank" in result.skipped and "fewer than dataset.calibration.min_corners" in result.skipped["blank"]
    assert result.num_frames == 3
    with pytest.raises(ValueError, match="no ChArUco corner was found in any calibration capture"):
        calibrate_with([("blank", blank)], rig, params)
    wrong_board = {**params["board"], "dictionary": "DICT_6X6_250"}
    with pytest.raises(ValueError, match="check dataset.calibration.board"):
        calibrate_with(captures[:2], rig, params, board=wrong_board)
    with pytest.raises(ValueError, match="is not an OpenCV aruco dictionary"):
        calibrate_with(captures[:2], rig, params, board={**params["board"], "dictionary": "DICT_NOPE"})
    with pytest.raises(ValueError, match="dataset.calibration.method must be one of"):
        calibrate_with(captures[:2], rig, params, method="magic")


def test_corner_depth_rejects_holes_and_edges():
    camera = Camera(width=40, height=30, fx=50.0, fy=50.0, cx=20.0, cy=15.0)
    depth = np.full(camera.shape, 800.0, dtype=np.float32)
    depth[:, 30:] = 1200.0  # an edge at column 30
    depth[5, 10] = np.nan
    pixels = np.array([[20.25, 15.5], [10.0, 5.0], [29.5, 20.0]])
    points = corner_points(depth, pixels, camera, window=5, max_step_mm=20.0)
    np.testing.assert_allclose(points[0], [(20.25 - 20) * 0.8 / 50, (15.5 - 15) * 0.8 / 50, 0.8])
    assert np.isnan(points[1]).all() and np.isnan(points[2]).all()


def test_a_wrong_intrinsic_still_gets_a_residual_for_the_gate(rendered):
    from dataclasses import replace

    rig, captures, params = rendered
    halved = replace(rig.hq, fx=rig.hq.fx / 2, fy=rig.hq.fy / 2)
    result = calibrate(captures, rig.lq, halved, CalibrationParams.from_params(params))
    assert result.rmse_mm is not None and result.rmse_mm > params["max_rmse_mm"]
