"""Rigid transforms as 4x4 matrices."""

from __future__ import annotations

import numpy as np

from depth_denoise.errors import InputError

ROTATION_TOLERANCE = 1e-6


def validate_extrinsic(T: object, name: str = "extrinsic") -> np.ndarray:
    """Return T as a (4,4) float64 rigid transform, or raise naming `name` and what is wrong."""
    matrix = np.asarray(T, dtype=np.float64)
    if matrix.shape != (4, 4):
        raise InputError(f"{name} must be a 4x4 matrix, got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise InputError(f"{name} has non-finite entries")
    if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0], atol=ROTATION_TOLERANCE):
        raise InputError(f"{name} must have last row [0, 0, 0, 1], got {matrix[3].tolist()}")
    rotation = matrix[:3, :3]
    orthogonality = np.abs(rotation.T @ rotation - np.eye(3)).max()
    if orthogonality > ROTATION_TOLERANCE:
        raise InputError(f"{name} rotation is not orthonormal (|RᵀR - I| = {orthogonality:.2e})")
    if np.linalg.det(rotation) < 0:
        raise InputError(f"{name} rotation has determinant -1: a reflection, not a rotation")
    return matrix


def fit_rigid(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The 4x4 rigid T minimising sum |T source_i - target_i|² over points (N,3), N >= 3
    (Arun et al. 1987 / Kabsch via SVD; the sign fix keeps det R = +1, never a reflection)."""
    if source.shape != target.shape or source.ndim != 2 or source.shape[1] != 3 or source.shape[0] < 3:
        raise InputError(f"need two (N,3) point sets with N >= 3, got {source.shape} and {target.shape}")
    source_mean, target_mean = source.mean(axis=0), target.mean(axis=0)
    covariance = (source - source_mean).T @ (target - target_mean)
    u, _, vt = np.linalg.svd(covariance)
    sign = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    rotation = vt.T @ np.diag([1.0, 1.0, sign]) @ u.T
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = target_mean - rotation @ source_mean
    return T


def rigid_residuals(T: np.ndarray, source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(N,) distances |T source_i - target_i| in the points' units."""
    return np.linalg.norm(source @ T[:3, :3].T + T[:3, 3] - target, axis=1)


def fit_rigid_robust(
    source: np.ndarray, target: np.ndarray, threshold: float, iterations: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """RANSAC over minimal 3-point samples, then least squares on the inliers, repeated until the
    inlier set is stable. threshold: inlier distance (points' units). Returns T and the inlier
    mask (N,)."""
    count = source.shape[0]
    if count < 3:
        raise InputError(f"need at least 3 correspondences, got {count}")
    best = np.zeros(count, dtype=bool)
    for _ in range(iterations):
        sample = rng.choice(count, size=3, replace=False)
        if np.linalg.matrix_rank(source[sample] - source[sample].mean(axis=0), tol=1e-9) < 2:
            continue  # collinear: no unique rotation
        inliers = rigid_residuals(fit_rigid(source[sample], target[sample]), source, target) < threshold
        if inliers.sum() > best.sum():
            best = inliers
    if best.sum() < 3:
        raise InputError(f"no 3 correspondences agree within {threshold}: the data is not one rigid motion")
    for _ in range(10):
        T = fit_rigid(source[best], target[best])
        inliers = rigid_residuals(T, source, target) < threshold
        if np.array_equal(inliers, best) or inliers.sum() < 3:
            break
        best = inliers
    return T, best


def rotation_angle_deg(R: np.ndarray) -> float:
    """The angle (degrees) of the 3x3 rotation R: atan2(2 sin θ, 2 cos θ), accurate for tiny angles
    (arccos of the trace is not)."""
    sine = np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return float(np.degrees(np.arctan2(sine, np.trace(R) - 1)))


def translation(offset: np.ndarray) -> np.ndarray:
    """4x4 transform moving by `offset` (3,), in the offset's units."""
    T = np.eye(4)
    T[:3, 3] = offset
    return T


def axis_rotation(axis: int, angle: float) -> np.ndarray:
    """3x3 rotation by `angle` radians about coordinate axis 0, 1 or 2."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = [k for k in range(3) if k != axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def rotation_xyz(angles: np.ndarray) -> np.ndarray:
    """3x3 rotation R = Rz Ry Rx of angles (3,) radians about x, y, z."""
    (cx, cy, cz), (sx, sy, sz) = np.cos(angles), np.sin(angles)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """4x4 world-from-camera pose at `eye` looking at `target` (camera x right, y down, z ahead;
    world z up)."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([right, down, forward])
    pose[:3, 3] = eye
    return pose


def facing_wall(distance_m: float, yaw_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Eye and target (3,) metres of a view 1 m above the floor along +y towards a wall
    `distance_m` away, turned `yaw_deg` from square (a real wall is never quite square)."""
    yaw = np.radians(yaw_deg)
    eye = np.array([0.0, distance_m * (1.0 - np.cos(yaw)), 1.0])
    return eye, eye + [np.sin(yaw), np.cos(yaw), 0.0]
