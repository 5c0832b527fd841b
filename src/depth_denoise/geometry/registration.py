"""Depth registration: a depth imager's depth forward-mapped into a color camera's view, as
librealsense's `align` does, and the depth stream that carries what it needs."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.geometry.camera import Camera
from depth_denoise.geometry.rigid import validate_extrinsic

#: the most color pixels one depth pixel's footprint spans along each axis (grazing surfaces)
MAX_FOOTPRINT_PX = 8


def align_to_color(depth: np.ndarray, imager: Camera, T_color_from_depth: np.ndarray, color: Camera) -> np.ndarray:
    """The depth imager's depth (h,w) mm in the `color` camera's view (H,W) mm (NaN: none), as
    librealsense's `align` forward-maps it: the two corners of each valid depth pixel, lifted at
    its measured depth and moved through `T_color_from_depth` (4x4, metres: the factory
    extrinsic), bound the color pixels it fills with its value; where several land on one pixel
    the nearest wins (a z-buffer), and color pixels no depth pixel reaches stay holes (behind
    edges, where the color camera sees what the depth imager does not)."""
    v, u = np.nonzero(np.isfinite(depth))
    z = depth[v, u]
    bounds = []
    for corner in (-0.5, 0.5):
        local = imager.lift(u + corner, v + corner, z / np.float32(1000.0)) @ T_color_from_depth[:3, :3].T
        local += T_color_from_depth[:3, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            bounds.append([np.floor(c + 0.5) for c in color.project(local)])
    (x0, y0), (x1, y1) = bounds
    low_x, high_x = np.minimum(x0, x1), np.maximum(x0, x1)
    low_y, high_y = np.minimum(y0, y1), np.maximum(y0, y1)
    inside = (local[:, 2] > 0) & (high_x >= 0) & (low_x < color.width) & (high_y >= 0) & (low_y < color.height)
    low_x, high_x = np.clip(low_x[inside], 0, color.width - 1), np.clip(high_x[inside], 0, color.width - 1)
    low_y, high_y = np.clip(low_y[inside], 0, color.height - 1), np.clip(high_y[inside], 0, color.height - 1)
    span_x = np.minimum(high_x - low_x, MAX_FOOTPRINT_PX - 1).astype(np.intp)
    span_y = np.minimum(high_y - low_y, MAX_FOOTPRINT_PX - 1).astype(np.intp)
    start, z = (low_y * color.width + low_x).astype(np.intp), z[inside]
    nearest = np.full(color.width * color.height, np.inf, np.float32)
    for dy in range(int(span_y.max(initial=0)) + 1):
        for dx in range(int(span_x.max(initial=0)) + 1):
            covers = (dx <= span_x) & (dy <= span_y)
            np.minimum.at(nearest, start[covers] + dy * color.width + dx, z[covers])
    return np.where(np.isfinite(nearest), nearest, np.nan).astype(np.float32).reshape(color.shape)


@dataclass(frozen=True, eq=False)
class DepthStream:
    """A depth camera's own stream before its registration to color (the D435's depth imager):
    its pinhole `camera` and the factory extrinsic `T_color_from_depth` (4x4, metres)."""

    camera: Camera
    T_color_from_depth: np.ndarray

    @classmethod
    def from_dict(cls, values: Any, name: str) -> DepthStream:
        """From `{camera: {width, height, fx, fy, cx, cy}, T_color_from_depth: 4x4}`; errors name `name`."""
        if not isinstance(values, Mapping) or not {"camera", "T_color_from_depth"} <= set(values):
            raise InputError(f"{name} needs camera (width, height, fx, fy, cx, cy) and T_color_from_depth (4x4)")
        return cls(Camera.from_dict(values["camera"], f"{name}.camera"),
                   validate_extrinsic(values["T_color_from_depth"], f"{name}.T_color_from_depth"))

    def to_dict(self) -> dict[str, Any]:
        """Plain numbers, for YAML and zarr attrs."""
        return {"camera": self.camera.to_dict(), "T_color_from_depth": np.asarray(self.T_color_from_depth).tolist()}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DepthStream) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(repr(self.to_dict()))

    def registered(self, depth: np.ndarray, color: Camera) -> np.ndarray:
        """This stream's depth (h,w) mm in the `color` camera's view (H,W) mm (`align_to_color`)."""
        return align_to_color(depth, self.camera, self.T_color_from_depth, color)
