import numpy as np
import pytest

from depth_denoise.geometry import fit_rigid, fit_rigid_robust, rigid_residuals, rotation_angle_deg


def random_rigid(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = q, rng.normal(scale=0.2, size=3)
    return T


def test_exact_correspondences_give_the_transform_to_1e9():
    rng = np.random.default_rng(0)
    T = random_rigid(rng)
    source = rng.uniform(-0.5, 0.5, (40, 3))
    target = source @ T[:3, :3].T + T[:3, 3]
    np.testing.assert_allclose(fit_rigid(source, target), T, atol=1e-9)


def test_a_reflection_is_never_returned():
    rng = np.random.default_rng(1)
    source = rng.uniform(-0.5, 0.5, (30, 3))
    mirrored = source * [1.0, 1.0, -1.0]  # the best orthogonal fit is a reflection
    T = fit_rigid(source, mirrored)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    # nearly planar points: unconstrained SVD flips the normal under noise
    planar = np.column_stack([rng.uniform(-1, 1, (30, 2)), rng.normal(scale=1e-4, size=30)])
    target = planar @ np.diag([1.0, -1.0, -1.0]) + rng.normal(scale=1e-3, size=(30, 3))
    assert np.linalg.det(fit_rigid(planar, target)[:3, :3]) == pytest.approx(1.0)


def test_twenty_percent_gross_outliers_are_rejected():
    rng = np.random.default_rng(2)
    T = random_rigid(rng)
    source = rng.uniform(-0.5, 0.5, (200, 3))
    target = source @ T[:3, :3].T + T[:3, 3] + rng.normal(scale=0.001, size=(200, 3))
    outliers = rng.choice(200, size=40, replace=False)
    target[outliers] += rng.uniform(0.05, 0.3, (40, 3)) * rng.choice([-1, 1], (40, 3))
    plain = fit_rigid(source, target)
    robust, inliers = fit_rigid_robust(source, target, threshold=0.01, iterations=200, rng=rng)
    assert not inliers[outliers].any() and inliers.sum() >= 155
    error = np.linalg.inv(T) @ robust
    assert rotation_angle_deg(error[:3, :3]) < 0.1 and np.linalg.norm(error[:3, 3]) < 1e-3
    assert rotation_angle_deg((np.linalg.inv(T) @ plain)[:3, :3]) > 1.0  # least squares alone is thrown off


def test_too_few_or_inconsistent_points_fail_clearly():
    rng = np.random.default_rng(3)
    with pytest.raises(ValueError, match="N >= 3"):
        fit_rigid(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="not one rigid motion"):
        fit_rigid_robust(rng.normal(size=(20, 3)), rng.normal(size=(20, 3)), 1e-6, 50, rng)


def test_angle_and_residuals_of_rigid_transforms():
    rng = np.random.default_rng(4)
    T = random_rigid(rng)
    for degrees in (1e-5, 0.05, 30.0, 179.0):
        angle = np.radians(degrees)
        about_z = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
        assert rotation_angle_deg(about_z) == pytest.approx(degrees, rel=1e-6)
    assert rotation_angle_deg(T[:3, :3] @ T[:3, :3].T) == pytest.approx(0.0, abs=1e-6)
    residual = rigid_residuals(T, np.zeros((1, 3)), T[:3, 3][None])
    assert residual[0] == pytest.approx(0.0)
