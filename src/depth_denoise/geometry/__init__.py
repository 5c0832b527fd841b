"""Pure-numpy camera geometry: pinhole cameras, unproject / transform / reproject, rigid checks."""

from depth_denoise.geometry.camera import Camera
from depth_denoise.geometry.projection import (
    overlap_box,
    pixel_rays,
    reproject,
    transform,
    unproject,
    valid_depth,
    warp,
)
from depth_denoise.geometry.rigid import validate_extrinsic

__all__ = [
    "Camera",
    "overlap_box",
    "pixel_rays",
    "reproject",
    "transform",
    "unproject",
    "valid_depth",
    "validate_extrinsic",
    "warp",
]
