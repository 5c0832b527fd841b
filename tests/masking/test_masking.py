"""Masking on synthetic scenes of primitives on a table, ray cast with Open3D."""

import numpy as np
import open3d as o3d
import pytest
from scipy.ndimage import binary_fill_holes

from depth_denoise.masking import LqMaskParams, MaskParams, lq_object_mask, object_mask, region_growing
from depth_denoise.masking.dbscan import dbscan
from depth_denoise.masking.mask import fill_holes
from tests.helpers import parameters
from tests.scenes import CAMERA, box, render, sphere


@pytest.fixture
def params() -> MaskParams:
    return MaskParams.from_params(parameters("dataset")["mask"])


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return (a & b).sum() / max((a | b).sum(), 1)


def test_each_object_is_found_and_the_plane_rejected(params):
    frame, labels = render([box((0.06, 0.06, 0.1), (-0.08, 0.0, 0.0)), sphere(0.04, (0.08, 0.02, 0.04))])
    mask = object_mask(frame, CAMERA, params)
    for label in (1, 2):
        assert (mask & (labels == label)).sum() / (labels == label).sum() > 0.9
    assert (mask & (labels == 0)).sum() < 0.05 * mask.sum()  # the table stays out
    assert iou(mask, labels > 0) > 0.85


def test_two_touching_objects_stay_inside_the_mask(params):
    frame, labels = render([box((0.05, 0.05, 0.08), (0.0, 0.0, 0.0)), box((0.05, 0.05, 0.05), (0.05, 0.0, 0.0))])
    mask = object_mask(frame, CAMERA, params)
    for label in (1, 2):
        assert (mask & (labels == label)).sum() / (labels == label).sum() > 0.9


def test_a_far_outlier_blob_is_dropped(params):
    frame, labels = render([box((0.06, 0.06, 0.08), (0.0, 0.0, 0.0)), sphere(0.008, (0.22, 0.05, 0.12))])
    assert (labels == 2).sum() > 10  # the blob is in view ...
    mask = object_mask(frame, CAMERA, params)
    assert not (mask & (labels == 2)).any()  # ... but not in the mask
    assert (mask & (labels == 1)).sum() / (labels == 1).sum() > 0.9


def test_a_frame_without_objects_gets_an_empty_mask(params):
    frame, _ = render([])
    assert not object_mask(frame, CAMERA, params).any()


def test_the_same_frame_gives_the_same_mask(params):
    frame, _ = render([sphere(0.04, (0.0, 0.0, 0.04))])
    np.testing.assert_array_equal(object_mask(frame, CAMERA, params), object_mask(frame, CAMERA, params))


def test_region_growing_splits_at_a_sharp_crease_and_keeps_a_smooth_curve():
    grid = np.stack(np.meshgrid(np.linspace(0, 0.1, 40), np.linspace(0, 0.1, 40)), -1).reshape(-1, 2)
    floor = np.column_stack([grid, np.zeros(len(grid))])
    wall = np.column_stack([np.zeros(len(grid)), grid[:, 1], grid[:, 0] + 0.0025])  # a 90 degree crease
    points = np.concatenate([floor, wall])
    normals = np.concatenate([np.tile([0, 0, 1.0], (len(grid), 1)), np.tile([1.0, 0, 0], (len(grid), 1))])
    labels = region_growing(points, normals, neighbours=20, angle_deg=7.5, min_cluster=100)
    assert len(set(labels[: len(grid)])) == 1 and len(set(labels[len(grid):])) == 1
    assert labels[0] != labels[-1]

    angle = np.linspace(0, np.pi, 200)  # half a cylinder of radius 5 cm: normals turn smoothly
    height = np.linspace(0, 0.1, 30)
    a, h = np.meshgrid(angle, height)
    curve = np.column_stack([0.05 * np.cos(a.ravel()), 0.05 * np.sin(a.ravel()), h.ravel()])
    curve_normals = np.column_stack([np.cos(a.ravel()), np.sin(a.ravel()), np.zeros(a.size)])
    labels = region_growing(curve, curve_normals, neighbours=20, angle_deg=7.5, min_cluster=100)
    assert (labels == labels[0]).all() and labels[0] >= 0

    tiny = region_growing(curve[:50], curve_normals[:50], neighbours=20, angle_deg=7.5, min_cluster=100)
    assert (tiny == -1).all()  # under min_cluster


def test_bad_mask_parameters_are_named():
    mask = parameters("dataset")["mask"]
    with pytest.raises(ValueError, match="dataset.mask.voxel_m must be a number > 0"):
        MaskParams.from_params({**mask, "voxel_m": 0})
    with pytest.raises(ValueError, match="dataset.mask.region_angle_deg is missing"):
        MaskParams.from_params({k: v for k, v in mask.items() if k != "region_angle_deg"})
    with pytest.raises(ValueError, match="min_height_m must be below"):
        MaskParams.from_params({**mask, "min_height_m": 0.5})
    lq_mask = parameters("dataset")["lq_mask"]
    for name in ("voxel_m", "plane_distance_m", "dbscan_eps_m"):  # a grid, a distance, a radius: none can be 0
        with pytest.raises(ValueError, match=f"dataset.lq_mask.{name} must be a number > 0"):
            LqMaskParams.from_params({**lq_mask, name: 0})


def test_the_support_plane_is_refit_to_its_inliers_and_reproducible(params):
    from depth_denoise.masking.mask import support_plane

    rng = np.random.default_rng(3)
    table = np.column_stack([rng.uniform(-0.3, 0.3, 20000), rng.uniform(-0.3, 0.3, 20000), np.zeros(20000)])
    table[:, 2] = 0.8 + 0.2 * table[:, 1] + rng.normal(0.0, 0.001, 20000)  # tilted, 1 mm noise
    clutter = rng.uniform([-0.1, -0.1, 0.5], [0.1, 0.1, 0.75], (6000, 3))  # an object in front
    points = np.vstack([table, clutter])
    plane = support_plane(points, params)
    expected = np.array([0.0, 0.2, -1.0, 0.8]) / np.linalg.norm([0.0, 0.2, -1.0])
    expected = expected if expected[3] > 0 else -expected
    np.testing.assert_allclose(plane, expected, atol=2e-3)
    assert all(np.array_equal(support_plane(points, params), plane) for _ in range(3))
    assert support_plane(np.zeros((5, 3)), params) is None  # no plane through one point


def test_the_lq_only_mask_finds_the_objects_without_the_hq_frame():
    frame, labels = render([box((0.08, 0.06, 0.05), (0.05, 0.0, 0.0)), sphere(0.04, (-0.08, 0.02, 0.04))])
    noisy = frame.lq_depth + np.random.default_rng(0).normal(0, 1.0, frame.lq_depth.shape).astype(np.float32)
    noisy[np.random.default_rng(1).random(noisy.shape) < 0.05] = np.nan  # D435-like holes on the objects
    mask = lq_object_mask(frame.lq_rgb, noisy, CAMERA, LqMaskParams.from_params(parameters("dataset")
                                                                                 ["lq_mask"]))
    assert iou(mask, labels > 0) > 0.9  # holes included: the true mask covers them


def test_a_frame_wider_than_lq_mask_width_px_is_masked_at_that_width():
    """The mask is computed on the area-downscaled frame and comes back at the frame's size."""
    from dataclasses import replace

    from depth_denoise.errors import InputError
    from depth_denoise.geometry import rescale

    frame, labels = render([box((0.08, 0.06, 0.05), (0.05, 0.0, 0.0)), sphere(0.04, (-0.08, 0.02, 0.04))])
    values = parameters("dataset")["lq_mask"]
    params = LqMaskParams.from_params({**values, "width_px": 180})
    mask = lq_object_mask(frame.lq_rgb, frame.lq_depth, CAMERA, params)
    assert mask.shape == CAMERA.shape and iou(mask, labels > 0) > 0.85
    small = lq_object_mask(rescale(frame.lq_rgb, 0.75), rescale(frame.lq_depth, 0.75), CAMERA.scaled(0.75),
                           replace(params, width_px=None))
    assert np.array_equal(rescale(mask, 0.75), small)  # (at its own size the mask differs)
    with pytest.raises(InputError, match="dataset.lq_mask.width_px must be an integer >= 1 or null"):
        LqMaskParams.from_params({**values, "width_px": 0})


def test_fill_holes_fills_what_the_mask_encloses_as_scipy_does():
    rng = np.random.default_rng(0)
    for density in (0.3, 0.5, 0.6, 0.7):
        for _ in range(10):
            mask = rng.random((40, 60)) < density
            np.testing.assert_array_equal(fill_holes(mask), binary_fill_holes(mask))
    ring = np.zeros((9, 9), bool)
    ring[2:7, 2:7], ring[3:6, 3:6] = True, False
    assert fill_holes(ring)[4, 4] and not fill_holes(ring)[0, 0]


def test_dbscan_gives_open3d_s_labels():
    rng = np.random.default_rng(0)
    for _ in range(20):  # blobs of varied density and spread, and noise: core, border and noise points
        centres = rng.uniform(-0.2, 0.2, (rng.integers(1, 6), 3))
        blobs = [c + rng.normal(0, rng.uniform(0.003, 0.02), (rng.integers(20, 400), 3)) for c in centres]
        points = rng.permutation(np.concatenate([*blobs, rng.uniform(-0.3, 0.3, (100, 3))]))
        eps, min_points = rng.uniform(0.005, 0.02), int(rng.integers(3, 15))
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        np.testing.assert_array_equal(dbscan(points, eps, min_points), cloud.cluster_dbscan(eps, min_points))
    # the border point at 2.0 mm is in reach of a core point of each cluster: it joins the one that
    # comes first, either way round
    line = np.array([[x, 0.0, 0.0] for x in (0.0, 0.4, 0.8, 1.2, 2.0, 2.8, 3.2, 3.6, 4.0)]) / 1000
    for points in (line, line[::-1]):
        np.testing.assert_array_equal(dbscan(points, 0.001, 4), [0, 0, 0, 0, 0, 1, 1, 1, 1])
    assert dbscan(np.zeros((0, 3)), 0.01, 3).shape == (0,)
