"""The Zivid One+ as the rig's HQ camera (the optional `zivid` package, imported only when used)."""

from __future__ import annotations

import datetime
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from depth_denoise.errors import CaptureError
from depth_denoise.geometry import Camera
from depth_denoise.rig.device import Shot

INSTALL = ("install the Zivid SDK (https://www.zivid.com/downloads), then the Python package: "
           "pip install -e '.[zivid]'")


def zivid_module() -> ModuleType:
    """The `zivid` package, or a CaptureError saying how to install it and the SDK it needs."""
    try:
        import zivid  # noqa: PLC0415 - optional: only a real rig needs it
        import zivid.capture_assistant  # noqa: PLC0415, F401
        import zivid.experimental.calibration  # noqa: PLC0415, F401
    except ImportError as error:
        raise CaptureError(f"the Zivid camera needs the zivid package and the Zivid SDK ({error}): {INSTALL}") from None
    return zivid


def point_cloud_rgbd(point_cloud: Any) -> tuple[np.ndarray, np.ndarray]:
    """A Zivid point cloud (`copy_data("xyz")`: (H,W,3) float32 mm, NaN missing; `copy_data("rgba")`:
    (H,W,4) uint8) → (H,W,3) uint8 RGB and (H,W) float32 depth in mm (z, NaN missing)."""
    xyz, rgba = np.asarray(point_cloud.copy_data("xyz")), np.asarray(point_cloud.copy_data("rgba"))
    if xyz.ndim != 3 or xyz.shape[2] != 3 or rgba.shape != (*xyz.shape[:2], 4):
        raise CaptureError(f"Zivid point cloud: xyz {xyz.shape} and rgba {rgba.shape} are not (H,W,3) and (H,W,4)")
    depth = xyz[..., 2].astype(np.float32)
    depth[~(depth > 0)] = np.nan
    return np.ascontiguousarray(rgba[..., :3], dtype=np.uint8), depth


class ZividCamera:
    """Connects to the first Zivid camera; settings from a YAML file saved by Zivid Studio or the
    SDK (`settings_file`), else from the SDK's capture assistant (within `max_capture_time_ms`)."""

    def __init__(self, settings_file: Path | None = None, max_capture_time_ms: int = 1200) -> None:
        self.settings_file, self.max_capture_time_ms = settings_file, max_capture_time_ms
        self.camera: Camera | None = None
        self.depth_stream = None  # one imager: its depth is in the color's view already
        self._zivid: ModuleType | None = None
        self._application = self._device = self._settings = self._intrinsics = None

    def open(self) -> None:
        """Connect and choose the settings (read the intrinsics from the SDK)."""
        if self.settings_file is not None and not Path(self.settings_file).is_file():
            raise CaptureError(f"{self.settings_file}: no such Zivid settings file (--zivid-settings)")
        zivid = self._zivid = zivid_module()
        self._application = zivid.Application()
        found = [f"{c.info.model_name} (S/N {c.info.serial_number})" for c in self._application.cameras()]
        if not found:
            raise CaptureError("no Zivid camera found (devices found: none); connect it and check it in Zivid Studio")
        try:
            self._device = self._application.connect_camera()
        except RuntimeError as error:
            raise CaptureError(f"cannot connect to the Zivid camera (devices found: {', '.join(found)}): "
                               f"{error}") from None
        if self.settings_file is not None:
            try:
                self._settings = zivid.Settings.load(str(self.settings_file))
            except RuntimeError as error:
                raise CaptureError(f"{self.settings_file}: not Zivid capture settings ({error})") from None
        else:
            assistant = zivid.capture_assistant
            self._settings = assistant.suggest_settings(self._device, assistant.SuggestSettingsParameters(
                max_capture_time=datetime.timedelta(milliseconds=self.max_capture_time_ms)))
        self._intrinsics = zivid.experimental.calibration.intrinsics(self._device).camera_matrix

    def capture(self) -> Shot:
        """One shot: (H,W,3) uint8 RGB and (H,W) float32 depth in mm (NaN missing), one imager."""
        try:
            capture = getattr(self._device, "capture_2d_3d", None) or self._device.capture
            with capture(self._settings) as frame:
                rgb, depth = point_cloud_rgbd(frame.point_cloud())
        except RuntimeError as error:
            raise CaptureError(f"Zivid camera lost: {error}") from None
        m = self._intrinsics
        self.camera = Camera(width=depth.shape[1], height=depth.shape[0], fx=m.fx, fy=m.fy, cx=m.cx, cy=m.cy)
        return Shot(rgb, depth)

    def close(self) -> None:
        """Disconnect."""
        if self._device is not None:
            self._device.disconnect()
        if self._application is not None:
            self._application.release()
