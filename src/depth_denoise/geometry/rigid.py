"""Rigid transforms as 4x4 matrices."""

from __future__ import annotations

import numpy as np

ROTATION_TOLERANCE = 1e-6


def validate_extrinsic(T: object, name: str = "extrinsic") -> np.ndarray:
    """Return T as a (4,4) float64 rigid transform, or raise naming `name` and what is wrong."""
    matrix = np.asarray(T, dtype=np.float64)
    if matrix.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 matrix, got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise ValueError(f"{name} has non-finite entries")
    if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0], atol=ROTATION_TOLERANCE):
        raise ValueError(f"{name} must have last row [0, 0, 0, 1], got {matrix[3].tolist()}")
    rotation = matrix[:3, :3]
    orthogonality = np.abs(rotation.T @ rotation - np.eye(3)).max()
    if orthogonality > ROTATION_TOLERANCE:
        raise ValueError(f"{name} rotation is not orthonormal (|RᵀR - I| = {orthogonality:.2e})")
    if np.linalg.det(rotation) < 0:
        raise ValueError(f"{name} rotation has determinant -1: a reflection, not a rotation")
    return matrix
