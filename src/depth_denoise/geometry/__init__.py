"""Pure-numpy camera geometry: pinhole cameras, unproject / transform / reproject, rigid fits."""

from depth_denoise.geometry.camera import Camera
from depth_denoise.geometry.projection import (
    overlap_box,
    pixel_rays,
    reproject,
    transform,
    unproject,
    valid_depth,
    warp,
    warp_within,
)
from depth_denoise.geometry.rigid import (
    fit_rigid,
    fit_rigid_robust,
    rigid_residuals,
    rotation_angle_deg,
    validate_extrinsic,
)

__all__ = [
    "Camera",
    "fit_rigid",
    "fit_rigid_robust",
    "overlap_box",
    "pixel_rays",
    "reproject",
    "rigid_residuals",
    "rotation_angle_deg",
    "transform",
    "unproject",
    "valid_depth",
    "validate_extrinsic",
    "warp",
    "warp_within",
]
