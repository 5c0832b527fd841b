"""Pure-numpy camera geometry: pinhole cameras, unproject / transform / reproject, rigid fits, depth registration."""

from depth_denoise.geometry.boxes import box_mask, objects_box
from depth_denoise.geometry.camera import Camera
from depth_denoise.geometry.edges import depth_steps, trusted_region
from depth_denoise.geometry.projection import (
    overlap_box,
    pixel_rays,
    reproject,
    transform,
    unproject,
    valid_depth,
    warp,
    warp_checked,
    warp_surface,
    warp_within,
    zero_filled,
)
from depth_denoise.geometry.registration import DepthStream, align_to_color
from depth_denoise.geometry.resize import check_image_scale, rescale, resize
from depth_denoise.geometry.rigid import (
    axis_rotation,
    facing_wall,
    fit_rigid,
    fit_rigid_robust,
    look_at,
    rigid_residuals,
    rotation_angle_deg,
    rotation_xyz,
    translation,
    validate_extrinsic,
)

__all__ = [
    "Camera",
    "DepthStream",
    "align_to_color",
    "axis_rotation",
    "box_mask",
    "check_image_scale",
    "depth_steps",
    "facing_wall",
    "fit_rigid",
    "fit_rigid_robust",
    "look_at",
    "objects_box",
    "overlap_box",
    "pixel_rays",
    "reproject",
    "rescale",
    "resize",
    "rigid_residuals",
    "rotation_angle_deg",
    "rotation_xyz",
    "translation",
    "trusted_region",
    "transform",
    "unproject",
    "valid_depth",
    "validate_extrinsic",
    "warp",
    "warp_checked",
    "warp_surface",
    "warp_within",
    "zero_filled",
]
