"""What a camera of the rig gives: one shot, and the protocol the capture session drives."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from depth_denoise.geometry import Camera, DepthStream


@dataclass(frozen=True)
class Shot:
    """One camera's capture: rgb (H,W,3) uint8, depth (H,W) float32 mm in the rgb's view (NaN
    missing) and, from a camera whose depth comes from an imager of its own (the D435), that
    depth as the imager streamed it, before its registration to color (h,w) float32 mm."""

    rgb: np.ndarray
    depth: np.ndarray
    native_depth: np.ndarray | None = None


class Device(Protocol):
    """A camera of the rig: `open()` connects, `capture()` gives a `Shot`, `camera` its color
    intrinsics and `depth_stream` its native depth's imager and extrinsic (None: it has no
    native depth), both known once it has captured."""

    camera: Camera | None
    depth_stream: DepthStream | None

    def open(self) -> None: ...

    def capture(self) -> Shot: ...

    def close(self) -> None: ...
