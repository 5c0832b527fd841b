import cv2
import numpy as np
import pytest

from depth_denoise.calibration import BoardParams, charuco_board
from depth_denoise.frames.align import Alignment
from depth_denoise.geometry import look_at, valid_depth, warp
from depth_denoise.rig.scene import ycb_mesh, ycb_names
from depth_denoise.rig.simulated import SimulatedRig


def rig_with(simulate_params, rig_params, board=None, **changes) -> SimulatedRig:
    return SimulatedRig.from_params({**simulate_params, **changes}, rig_params, board)


def test_meshes_load_from_the_installed_package_in_metres():
    mesh = ycb_mesh("003_cracker_box")
    extent = mesh.get_max_bound().numpy() - mesh.get_min_bound().numpy()
    assert sorted(np.round(extent, 2)) == pytest.approx([0.07, 0.16, 0.21], abs=0.01)  # the box, in m
    assert mesh.get_min_bound().numpy()[2] == pytest.approx(0.0, abs=1e-6)  # resting on z = 0
    on_side = ycb_mesh("003_cracker_box", 1)
    assert on_side.get_max_bound().numpy()[2] == pytest.approx(0.16, abs=0.01)  # lying down
    assert "061_foam_brick" in ycb_names()


def test_same_seed_same_bytes_other_seed_other_scene(simulate_params, rig_params):
    first = rig_with(simulate_params, rig_params).render(1)
    again = rig_with(simulate_params, rig_params).render(1)
    other = rig_with(simulate_params, rig_params, seed=7).render(1)
    for key, values in first.arrays().items():
        np.testing.assert_array_equal(values, again.arrays()[key])
    assert not np.array_equal(first.lq_depth, other.lq_depth, equal_nan=True)


def test_cameras_are_scaled_and_objects_are_in_both_views(simulate_params, rig_params):
    rig = rig_with(simulate_params, rig_params)
    assert (rig.lq.width, rig.lq.height, rig.hq.width, rig.hq.height) == (192, 108, 192, 120)
    for index in range(3):
        pair, truth = rig.render(index), rig.ground_truth(index)
        assert pair.lq_depth.shape == (108, 192) and pair.hq_rgb.shape == (120, 192, 3)
        assert truth["mask"].any() and truth["mask"].shape == (108, 192)
        assert set(np.unique(truth["object_ids"])) - {0} <= set(range(1, len(truth["object_names"]) + 1))
        hq_sees_objects = warp(pair.hq_depth, rig.hq, rig.lq, rig.T_lq_from_hq)[0]
        assert np.isfinite(hq_sees_objects[truth["mask"]]).mean() > 0.3
        assert valid_depth(pair.hq_depth).mean() > 0.8 and valid_depth(pair.lq_depth).mean() > 0.8


def test_noise_free_lq_and_hq_agree_through_the_true_extrinsic(simulate_params, rig_params):
    rig = rig_with(simulate_params, rig_params, resolution_scale=0.5)
    scene, view = rig.scene(2)
    lq_truth = rig.ground_truth(2)["lq_depth"]
    hq_truth = scene.cast(rig.hq, view.hq).depth
    aligned, _ = warp(hq_truth, rig.hq, rig.lq, rig.T_lq_from_hq)
    smooth = cv2.morphologyEx(np.nan_to_num(lq_truth), cv2.MORPH_GRADIENT, np.ones((5, 5))) < 10.0  # no edges
    both = np.isfinite(lq_truth) & np.isfinite(aligned) & smooth
    error = np.abs(lq_truth - aligned)[both]
    assert both.sum() > 10_000
    assert np.median(error) < 0.5 and np.percentile(error, 95) < 1.0  # sub-millimetre


def test_calibration_board_is_detected_in_both_views(simulate_params, rig_params, board_params):
    rig = rig_with(simulate_params, rig_params, board_params, resolution_scale=0.25)
    detector = cv2.aruco.CharucoDetector(charuco_board(BoardParams.from_params(board_params)))
    corners = (board_params["squares_x"] - 1) * (board_params["squares_y"] - 1)
    for index in range(3):
        pair = rig.render_calibration(index)
        for rgb in (pair.lq_rgb, pair.hq_rgb):
            found, ids, _, _ = detector.detectBoard(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY))
            assert found is not None and len(found) >= corners // 2


def test_realism_on_objects_lies_in_the_papers_range(simulate_params, rig_params):
    """A smoke check of the bar the benchmark measures on more frames (bench/simulate.py)."""
    rig = rig_with(simulate_params, rig_params, resolution_scale=0.25)
    alignment = Alignment(lq=rig.lq, hq=rig.hq, T_lq_from_hq=rig.T_lq_from_hq)
    means = []
    for index in range(6):
        frame, mask = alignment.align(rig.render(index)), rig.ground_truth(index)["mask"]
        both = mask & np.isfinite(frame.lq_depth) & np.isfinite(frame.hq_depth)
        means.append(np.abs(frame.lq_depth - frame.hq_depth)[both].mean())
    assert 3.0 < np.median(means) < 20.0


def test_look_at_points_the_optical_axis_at_the_target():
    pose = look_at(np.array([0.0, -0.5, 0.6]), np.zeros(3))
    np.testing.assert_allclose(pose[:3, 2], np.array([0.0, 0.5, -0.6]) / np.hypot(0.5, 0.6))
    assert pose[2, 1] < 0  # image "down" points down in the world
    assert np.linalg.det(pose[:3, :3]) == pytest.approx(1.0)


@pytest.mark.parametrize(("change", "message"), [
    ({"objects": ["003_cracker_box", "999_unicorn"], "objects_per_scene": [1, 2]},
     "unknown YCB object '999_unicorn'.*valid: 002_master_chef_can"),
    ({"resolution_scale": 0}, "simulate.resolution_scale must be a number > 0, got 0"),
    ({"num_frames": -1}, "simulate.num_frames must be an integer >= 1"),
    ({"objects_per_scene": [0, 2]}, "simulate.objects_per_scene"),
    ({"placement_radius_m": 0}, "simulate.placement_radius_m must be a number > 0"),
    ({"lq_model": "time_of_flight"}, r"simulate.lq_model must be one of \('active_stereo', 'additive'\)"),
    ({"true_extrinsic": np.diag([1.0, 1.0, -1.0, 1.0]).tolist()},
     "simulate.true_extrinsic rotation has determinant -1"),
])
def test_bad_parameters_are_named(simulate_params, rig_params, change, message):
    with pytest.raises(ValueError, match=message):
        SimulatedRig.from_params({**simulate_params, **change}, rig_params)


def test_bad_intrinsics_are_named(simulate_params, rig_params):
    with pytest.raises(ValueError, match="rig.hq: camera fx must be positive"):
        SimulatedRig.from_params(simulate_params, {**rig_params, "hq": {**rig_params["hq"], "fx": -1.0}})


def test_objects_that_cannot_be_placed_fail_clearly(simulate_params, rig_params):
    crowded = {"objects_per_scene": [4, 4], "placement_radius_m": 0.01, "placement_tries": 5, "position_tries": 3}
    with pytest.raises(ValueError, match="could not place objects without overlap inside both views in 5 tries"):
        rig_with(simulate_params, rig_params, **crowded).render(0)
