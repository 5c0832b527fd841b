import numpy as np
import open3d as o3d
import pytest

from depth_denoise.geometry import (
    Camera,
    look_at,
    overlap_box,
    reproject,
    transform,
    unproject,
    valid_depth,
    warp,
    warp_checked,
    warp_surface,
)
from tests.scenes import box, cast_depth

CAMERA = Camera(width=64, height=48, fx=60.0, fy=62.0, cx=31.3, cy=23.6)


def random_depth(rng: np.random.Generator, camera: Camera = CAMERA, invalid: float = 0.2) -> np.ndarray:
    depth = rng.uniform(400, 1500, camera.shape).astype(np.float32)
    depth[rng.random(camera.shape) < invalid / 2] = np.nan
    depth[rng.random(camera.shape) < invalid / 2] = 0
    return depth


def test_identity_round_trip_reproduces_every_valid_depth_exactly():
    rng = np.random.default_rng(0)
    depth = random_depth(rng)
    rgb = rng.integers(0, 256, (*CAMERA.shape, 3), dtype=np.uint8)
    points, colors = unproject(depth, CAMERA, rgb)
    assert points.shape == (np.count_nonzero(valid_depth(depth)), 3)
    back, back_rgb = reproject(points, colors, CAMERA)
    valid = valid_depth(depth)
    np.testing.assert_array_equal(back[valid], depth[valid])
    assert np.isnan(back[~valid]).all()
    np.testing.assert_array_equal(back_rgb[valid], rgb[valid])
    assert (back_rgb[~valid] == 0).all()


def test_unprojection_follows_the_pinhole_equations():
    depth = np.full(CAMERA.shape, np.nan, dtype=np.float32)
    depth[10, 20] = 800.0
    points, _ = unproject(depth, CAMERA)
    np.testing.assert_allclose(points, [[(20 - 31.3) * 0.8 / 60.0, (10 - 23.6) * 0.8 / 62.0, 0.8]])


def test_known_rigid_motion_moves_a_plane_to_the_predicted_pixels():
    depth = np.full(CAMERA.shape, 1000.0, dtype=np.float32)  # fronto-parallel plane at 1 m
    points, _ = unproject(depth, CAMERA)
    T = np.eye(4)
    T[:3, 3] = [0.05, -0.02, 0.25]  # move 5 cm right, 2 cm up, 25 cm away
    moved, _ = reproject(transform(points, T), None, CAMERA)
    # a pixel (u, v) at 1 m lands at u' = fx (x + 0.05) / 1.25 + cx, with depth 1250 mm
    u, v = 20, 30
    x, y = (u - CAMERA.cx) / CAMERA.fx, (v - CAMERA.cy) / CAMERA.fy
    u_new = round(CAMERA.fx * (x + 0.05) / 1.25 + CAMERA.cx)
    v_new = round(CAMERA.fy * (y - 0.02) / 1.25 + CAMERA.cy)
    assert moved[v_new, u_new] == pytest.approx(1250.0)
    assert np.nanmin(moved) == pytest.approx(1250.0) and np.nanmax(moved) == pytest.approx(1250.0)
    # the plane shrinks by 1/1.25 about the shifted centre: it no longer fills the image
    assert 0.5 < np.isfinite(moved).mean() < 0.75


def test_fused_transform_equals_transform_then_reproject(extrinsic):
    rng = np.random.default_rng(1)
    depth = random_depth(rng)
    points, _ = unproject(depth, CAMERA)
    fused, _ = reproject(points, None, CAMERA, T=extrinsic)
    separate, _ = reproject(transform(points, extrinsic), None, CAMERA)
    np.testing.assert_array_equal(np.isfinite(fused), np.isfinite(separate))
    np.testing.assert_allclose(fused, separate, rtol=1e-6)


def test_nearest_point_wins_a_pixel_whatever_the_order():
    near, far = [0.01, 0.0, 0.5], [0.02, 0.0, 1.0]  # both land on the same pixel
    for points, colors in (([near, far], [[255, 0, 0], [0, 0, 255]]), ([far, near], [[0, 0, 255], [255, 0, 0]])):
        depth, rgb = reproject(np.array(points), np.array(colors, dtype=np.uint8), CAMERA)
        assert np.count_nonzero(np.isfinite(depth)) == 1
        assert np.nanmin(depth) == pytest.approx(500.0)
        assert rgb[np.isfinite(depth)].tolist() == [[255, 0, 0]]


def test_points_behind_or_outside_the_camera_are_dropped():
    points = np.array([[0.0, 0.0, -1.0], [10.0, 0.0, 1.0], [0.0, 0.0, 0.0], [np.nan, 0.0, 1.0]])
    depth, _ = reproject(points, None, CAMERA)
    assert np.isnan(depth).all()


def test_unprojection_agrees_with_open3d():
    rng = np.random.default_rng(2)
    depth = random_depth(rng)
    rgb = rng.integers(0, 256, (*CAMERA.shape, 3), dtype=np.uint8)
    intrinsic = o3d.camera.PinholeCameraIntrinsic(CAMERA.width, CAMERA.height, CAMERA.fx, CAMERA.fy, CAMERA.cx,
                                                  CAMERA.cy)
    rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
        o3d.geometry.Image(rgb), o3d.geometry.Image(np.nan_to_num(depth)), depth_scale=1000.0, depth_trunc=10.0,
        convert_rgb_to_intensity=False)
    cloud = o3d.geometry.PointCloud.create_from_rgbd_image(rgbd, intrinsic)
    points, colors = unproject(depth, CAMERA, rgb)
    np.testing.assert_allclose(points, np.asarray(cloud.points), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(colors / 255.0, np.asarray(cloud.colors), atol=1e-6)


def plane_depth(camera: Camera, normal: np.ndarray, offset_mm: float) -> np.ndarray:
    """(H,W) mm of the plane normal · X = offset_mm seen by `camera` at its pixel centres."""
    rows, cols = np.mgrid[: camera.height, : camera.width]
    rays = np.stack([(cols - camera.cx) / camera.fx, (rows - camera.cy) / camera.fy, np.ones(camera.shape)], -1)
    return (offset_mm / (rays @ normal)).astype(np.float32)


def lq_plane(normal_lq: np.ndarray, offset_lq_mm: float, extrinsic: np.ndarray) -> tuple[np.ndarray, float]:
    """The same plane in the HQ frame: X_lq = R X_hq + t."""
    R, t = extrinsic[:3, :3], extrinsic[:3, 3] * 1000.0
    return R.T @ normal_lq, offset_lq_mm - normal_lq @ t


def tilted_table(rig_params: dict, extrinsic: np.ndarray, scale: float):
    """The LQ and HQ cameras at `scale`, the LQ view's depth (mm) of a table seen from above, the
    HQ's with a hole, and random HQ colors."""
    lq = Camera.from_dict(rig_params["lq"]).scaled(scale)
    hq = Camera.from_dict(rig_params["hq"]).scaled(scale)
    normal = np.array([0.1, -0.6, -0.8]) / np.linalg.norm([0.1, -0.6, -0.8])
    truth = plane_depth(lq, normal, -700.0)
    depth = plane_depth(hq, *lq_plane(normal, -700.0, extrinsic))
    depth[5:9, 10:30] = np.nan
    return lq, hq, truth, depth, np.random.default_rng(3).integers(0, 256, (*hq.shape, 3), dtype=np.uint8)


@pytest.mark.parametrize("scale", [0.1, 0.25])
def test_warp_gives_the_surface_depth_at_each_pixel_centre(rig_params, extrinsic, scale):
    lq, hq, truth, depth, rgb = tilted_table(rig_params, extrinsic, scale)
    plain, plain_rgb = reproject(*unproject(depth, hq, rgb), lq, T=extrinsic)
    warped, warped_rgb = warp(depth, hq, lq, extrinsic, rgb)
    both = np.isfinite(warped) & np.isfinite(plain)
    assert (np.isfinite(warped) == np.isfinite(plain)).mean() > 0.995  # float32 may round a border the other way
    error, plain_error = warped[both] - truth[both], plain[both] - truth[both]
    assert np.median(np.abs(error)) < 0.01 and abs(error.mean()) < 0.05
    assert plain_error.mean() < -0.5  # the nearest point of each footprint: biased towards the camera
    assert (warped_rgb[both] == plain_rgb[both]).all(axis=1).mean() > 0.99  # the same winners


def test_warp_agrees_with_a_plain_reprojection_where_there_is_no_footprint_to_bias(rig_params, extrinsic):
    lq = Camera.from_dict(rig_params["lq"]).scaled(0.1)
    hq = Camera.from_dict(rig_params["hq"]).scaled(0.1)
    depth = plane_depth(hq, *lq_plane(np.array([0.0, 0.0, 1.0]), 800.0, extrinsic))  # parallel to the LQ image
    plain, _ = reproject(*unproject(depth, hq), lq, T=extrinsic)
    warped, _ = warp(depth, hq, lq, extrinsic)
    both = np.isfinite(warped) & np.isfinite(plain)
    np.testing.assert_allclose(warped[both], plain[both], atol=0.01)


def test_warp_does_not_carry_depth_across_a_discontinuity():
    depth = np.full(CAMERA.shape, 900.0, np.float32)
    depth[:, 32:] = 600.0  # a step
    warped, _ = warp(depth, CAMERA, CAMERA, np.eye(4))
    np.testing.assert_allclose(warped, depth, atol=1e-3)


@pytest.mark.parametrize("scale", [0.1, 0.25])
def test_warp_surface_gives_a_planes_depth_and_warp_checked_keeps_the_splat_there(rig_params, extrinsic, scale):
    lq, hq, truth, depth, rgb = tilted_table(rig_params, extrinsic, scale)
    surface = warp_surface(depth, hq, lq, extrinsic)
    splat, splat_rgb = warp(depth, hq, lq, extrinsic, rgb)
    seen = np.isfinite(surface)
    # the outline of what the source saw, less up to half a pixel
    assert seen.sum() > 0.97 * np.isfinite(splat).sum() and not (seen & ~np.isfinite(splat)).any()
    assert np.abs(surface - truth)[seen].max() < 0.01  # exact for a plane, up to float32
    checked, checked_rgb = warp_checked(depth, hq, lq, extrinsic, rgb)
    np.testing.assert_array_equal(np.isfinite(checked), seen)  # on a plane the two agree wherever both render
    np.testing.assert_array_equal(checked[seen], splat[seen])
    np.testing.assert_array_equal(checked_rgb[seen], splat_rgb[seen])
    assert (checked_rgb[~seen] == 0).all()


def test_warp_checked_shows_no_background_through_a_surface_the_source_saw_at_a_grazing_angle():
    """A plate seen at 5 degrees by the source camera and at about 20 by the target 15 cm beside
    it: the source samples it sparsely, and a point splat lets the wall behind show through."""
    camera = Camera(width=160, height=120, fx=150.0, fy=150.0, cx=79.5, cy=59.5)
    plate = box((0.002, 0.2, 0.15), (0.0, 0.0, -0.075))
    plate.rotate(o3d.core.Tensor(o3d.geometry.get_rotation_matrix_from_xyz((0.0, 0.0, np.deg2rad(-5.0)))),
                 o3d.core.Tensor(np.zeros(3)))
    wall = box((2.0, 0.001, 2.0), (0.0, 0.4, -1.0))
    source_pose = look_at(np.array([0.0, -0.6, 0.0]), np.array([0.0, 0.0, 0.0]))
    target_pose = look_at(np.array([0.15, -0.58, 0.0]), np.array([0.0, 0.0, 0.0]))
    source, _ = cast_depth([plate, wall], camera, source_pose)
    truth, labels = cast_depth([plate, wall], camera, target_pose)
    T = np.linalg.inv(target_pose) @ source_pose
    on_plate = labels == 0

    def wall_through(depth: np.ndarray) -> int:  # plate pixels given the wall's depth
        return int((on_plate & (depth > truth + 50.0)).sum())

    def plate_right(depth: np.ndarray) -> int:  # plate pixels given the plate's depth
        return int((on_plate & (np.abs(depth - truth) < 5.0)).sum())

    splat, _ = warp(source, camera, camera, T)
    surface = warp_surface(source, camera, camera, T)
    checked, _ = warp_checked(source, camera, camera, T)
    assert wall_through(splat) > 0.5 * on_plate.sum()  # what the scene is for: the splat's failure
    assert wall_through(surface) <= wall_through(splat) / 20
    assert plate_right(surface) > 0.8 * on_plate.sum() and plate_right(surface) > 3 * plate_right(splat)
    assert wall_through(checked) <= wall_through(splat) / 20 and plate_right(checked) > 0.8 * plate_right(splat)
    both = np.isfinite(checked) & np.isfinite(truth)
    assert np.median(np.abs(checked - truth)[both]) < 1.0  # the wall too


def test_overlap_box_is_seen_by_both_cameras(rig_params, extrinsic):
    lq = Camera.from_dict(rig_params["lq"]).scaled(0.25)
    hq = Camera.from_dict(rig_params["hq"]).scaled(0.25)
    u0, v0, width, height = overlap_box(hq, lq, extrinsic, (0.5, 1.0))
    assert 0 <= u0 and u0 + width <= lq.width and 0 <= v0 and v0 + height <= lq.height
    for depth_mm in (500.0, 750.0, 1000.0):  # an HQ plane at each depth covers the whole box
        seen, _ = warp(np.full(hq.shape, depth_mm, dtype=np.float32), hq, lq, extrinsic)
        assert np.isfinite(seen[v0 : v0 + height, u0 : u0 + width]).mean() > 0.99
    with pytest.raises(ValueError, match="near <= far"):
        overlap_box(hq, lq, extrinsic, (1.0, 0.5))


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match="camera expects"):
        unproject(np.ones((10, 10), dtype=np.float32), CAMERA)
