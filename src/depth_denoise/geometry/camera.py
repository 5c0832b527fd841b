"""The pinhole camera model shared by every stage."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from depth_denoise.errors import InputError

_FIELDS = ("width", "height", "fx", "fy", "cx", "cy")


@dataclass(frozen=True)
class Camera:
    """Pinhole intrinsics in pixels; pixel (u, v) is column u, row v, centres at integers."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        for field in _FIELDS:
            value = getattr(self, field)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
                raise InputError(f"camera {field} must be a finite number, got {value!r}")
            if field in ("width", "height", "fx", "fy") and value <= 0:
                raise InputError(f"camera {field} must be positive, got {value!r}")
        if int(self.width) != self.width or int(self.height) != self.height:
            raise InputError(f"camera width and height must be integers, got {self.width}x{self.height}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], name: str = "camera") -> Camera:
        """Build from a `{width, height, fx, fy, cx, cy}` mapping; errors name `name.<key>`."""
        missing = [f for f in _FIELDS if f not in values]
        if missing:
            raise InputError(f"{name} is missing {', '.join(missing)} (needs {', '.join(_FIELDS)})")
        try:
            return cls(**{f: values[f] for f in _FIELDS})
        except ValueError as error:
            raise InputError(f"{name}: {error}") from None

    def to_dict(self) -> dict[str, float]:
        """The intrinsics as plain numbers, for YAML and zarr attrs."""
        return asdict(self)

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape (height, width)."""
        return int(self.height), int(self.width)

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 intrinsic matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def lift(self, u: np.ndarray, v: np.ndarray, z: np.ndarray | float) -> np.ndarray:
        """Points (N,3) in the camera frame at pixels (u, v) (N,) (sub-pixel allowed) and depths z
        (paper eqs. 1-3: x = (u - cx) z / fx, y = (v - cy) z / fy), in z's units."""
        z = np.broadcast_to(np.asarray(z, dtype=np.float64), np.shape(u))
        return np.column_stack([(u - self.cx) / self.fx * z, (v - self.cy) / self.fy * z, z])

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sub-pixel coordinates (u, v) (...) of points (...,3) in the camera frame (any units):
        u = fx x / z + cx, v = fy y / z + cy, in the points' dtype; `lift`'s inverse."""
        x, y, z = points[..., 0], points[..., 1], points[..., 2]
        return self.fx * x / z + self.cx, self.fy * y / z + self.cy

    def scaled(self, scale: float) -> Camera:
        """The same camera at `scale` times the resolution (pixel centres kept consistent)."""
        if not scale > 0:
            raise InputError(f"resolution scale must be positive, got {scale}")
        return Camera(
            width=max(1, round(self.width * scale)),
            height=max(1, round(self.height * scale)),
            fx=self.fx * scale,
            fy=self.fy * scale,
            cx=(self.cx + 0.5) * scale - 0.5,
            cy=(self.cy + 0.5) * scale - 0.5,
        )

    def cropped(self, box: tuple[int, int, int, int]) -> Camera:
        """The camera seeing only pixels `box = (u0, v0, width, height)` of this one."""
        u0, v0, width, height = box
        if u0 < 0 or v0 < 0 or width <= 0 or height <= 0 or u0 + width > self.width or v0 + height > self.height:
            raise InputError(f"crop box {box} does not lie inside a {self.width}x{self.height} image")
        return Camera(width=width, height=height, fx=self.fx, fy=self.fy, cx=self.cx - u0, cy=self.cy - v0)
