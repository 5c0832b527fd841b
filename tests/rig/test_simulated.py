import numpy as np
import pytest

from depth_denoise.geometry import unproject, valid_depth
from depth_denoise.rig.scene import ycb_mesh, ycb_names
from depth_denoise.rig.simulated import SimulatedRig, look_at


def test_meshes_load_from_the_installed_package_in_metres():
    mesh = ycb_mesh("003_cracker_box")
    extent = mesh.get_max_bound().numpy() - mesh.get_min_bound().numpy()
    assert sorted(np.round(extent, 2)) == pytest.approx([0.07, 0.16, 0.21], abs=0.01)  # the box, in m
    assert mesh.get_min_bound().numpy()[2] == pytest.approx(0.0, abs=1e-6)  # resting on z = 0
    assert "061_foam_brick" in ycb_names()


def test_same_seed_same_bytes_other_seed_other_scene(simulate_params, rig_params):
    first = SimulatedRig.from_params(simulate_params, rig_params).render(1)
    again = SimulatedRig.from_params(simulate_params, rig_params).render(1)
    other = SimulatedRig.from_params({**simulate_params, "seed": 7}, rig_params).render(1)
    for key in ("lq_rgb", "lq_depth", "hq_rgb", "hq_depth"):
        np.testing.assert_array_equal(getattr(first, key), getattr(again, key))
    assert not np.array_equal(first.lq_depth, other.lq_depth, equal_nan=True)


def test_cameras_are_scaled_and_the_rig_looks_at_the_table(simulate_params, rig_params):
    rig = SimulatedRig.from_params(simulate_params, rig_params)
    assert (rig.lq.width, rig.lq.height, rig.hq.width, rig.hq.height) == (192, 108, 192, 120)
    pair = rig.render(0)
    assert pair.lq_depth.shape == (108, 192) and pair.hq_rgb.shape == (120, 192, 3)
    points, _ = unproject(pair.lq_depth, rig.lq)
    assert 0.3 < np.median(points[:, 2]) < 1.5  # the table is 0.5-1 m ahead
    assert valid_depth(pair.hq_depth).mean() > 0.9


def test_look_at_points_the_optical_axis_at_the_target():
    pose = look_at(np.array([0.0, -0.5, 0.6]), np.zeros(3))
    forward = pose[:3, 2]
    np.testing.assert_allclose(forward, np.array([0.0, 0.5, -0.6]) / np.hypot(0.5, 0.6))
    assert pose[2, 1] < 0  # image "down" points down in the world
    assert np.linalg.det(pose[:3, :3]) == pytest.approx(1.0)


@pytest.mark.parametrize(("change", "message"), [
    ({"objects": ["003_cracker_box", "999_unicorn"]}, "unknown YCB object '999_unicorn'.*valid: 002_master_chef_can"),
    ({"resolution_scale": 0}, "simulate.resolution_scale must be positive"),
    ({"num_frames": 0}, "simulate.num_frames must be at least 1"),
    ({"objects_per_scene": [0, 2]}, "simulate.objects_per_scene"),
])
def test_bad_parameters_are_named(simulate_params, rig_params, change, message):
    with pytest.raises(ValueError, match=message):
        SimulatedRig.from_params({**simulate_params, **change}, rig_params)


def test_objects_that_cannot_be_placed_fail_clearly(simulate_params, rig_params):
    crowded = {**simulate_params, "objects_per_scene": [4, 4], "placement_radius_m": 0.01, "placement_tries": 5}
    with pytest.raises(ValueError, match="could not place .* without overlap in 5 tries"):
        SimulatedRig.from_params(crowded, rig_params).render(0)
