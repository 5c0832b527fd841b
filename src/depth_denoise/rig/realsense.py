"""The Intel RealSense D435 as the rig's LQ camera (pyrealsense2): depth aligned to color, and
as its depth imager streamed it."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyrealsense2 as rs

from depth_denoise.errors import CaptureError
from depth_denoise.geometry import Camera, DepthStream
from depth_denoise.rig.device import Shot

PLAYBACK_POLL_MS = 100  # how often a `RealSenseCamera` waiting for a frame asks whether its recording has ended


def intrinsics_of(camera: Camera) -> rs.intrinsics:
    """librealsense's intrinsics of a pinhole camera (no distortion)."""
    intrinsics = rs.intrinsics()
    intrinsics.width, intrinsics.height = camera.width, camera.height
    intrinsics.fx, intrinsics.fy, intrinsics.ppx, intrinsics.ppy = camera.fx, camera.fy, camera.cx, camera.cy
    intrinsics.model, intrinsics.coeffs = rs.distortion.none, [0.0] * 5
    return intrinsics


def matrix_of(extrinsics: rs.extrinsics) -> np.ndarray:
    """librealsense's extrinsics (rotation column-major, translation in metres) as a 4x4 matrix."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(extrinsics.rotation, dtype=np.float64).reshape(3, 3).T
    T[:3, 3] = extrinsics.translation
    return T


def camera_from_intrinsics(i: rs.intrinsics) -> Camera:
    """Our pinhole camera of librealsense's intrinsics (distortion coefficients left out)."""
    return Camera(width=i.width, height=i.height, fx=i.fx, fy=i.fy, cx=i.ppx, cy=i.ppy)


class RealSenseCamera:
    """Depth (z16) and color (rgb8) streams at `fps`, each shot taken after `warmup_frames`
    (auto exposure settles on the new scene), depth aligned to the color view by the SDK and
    scaled by the device's depth units. `playback`: a recording (.db3 or .bag) instead of a
    device; `serial`: one of several connected cameras."""

    def __init__(self, serial: str | None = None, playback: Path | None = None,
                 depth_size: tuple[int, int] = (1280, 720), color_size: tuple[int, int] = (1920, 1080),
                 fps: int = 30, warmup_frames: int = 30, timeout_ms: int = 5000) -> None:
        self.serial, self.playback = serial, playback
        self.depth_size, self.color_size, self.fps = depth_size, color_size, fps
        self.warmup_frames, self.timeout_ms = warmup_frames, timeout_ms
        self.camera: Camera | None = None
        self.depth_stream: DepthStream | None = None
        self._pipeline = rs.pipeline()
        self._align = rs.align(rs.stream.color)
        self._depth_scale_mm = 1.0
        self._playback: rs.playback | None = None

    def open(self) -> None:
        """Start the streams and read the color intrinsics (those of the aligned depth)."""
        config = rs.config()
        if self.playback is not None:
            if not Path(self.playback).is_file():
                raise CaptureError(f"{self.playback}: no such RealSense recording")
            config.enable_device_from_file(str(self.playback), repeat_playback=False)
        else:
            self._check_connected()
            if self.serial:
                config.enable_device(self.serial)
        config.enable_stream(rs.stream.depth, *self.depth_size, rs.format.z16, self.fps)
        config.enable_stream(rs.stream.color, *self.color_size, rs.format.rgb8, self.fps)
        try:
            profile = self._pipeline.start(config)
        except RuntimeError as error:
            raise CaptureError(f"RealSense: cannot stream depth {self.depth_size[0]}x{self.depth_size[1]} z16 and "
                               f"color {self.color_size[0]}x{self.color_size[1]} rgb8 at {self.fps} fps "
                               f"({error})") from None
        device = profile.get_device()
        if device.is_playback():
            self._playback = device.as_playback()
            self._playback.set_real_time(False)  # every recorded frame, none dropped
        self._depth_scale_mm = device.first_depth_sensor().get_depth_scale() * 1000.0
        color = profile.get_stream(rs.stream.color).as_video_stream_profile()
        depth = profile.get_stream(rs.stream.depth).as_video_stream_profile()
        self.camera = camera_from_intrinsics(color.get_intrinsics())
        self.depth_stream = DepthStream(camera_from_intrinsics(depth.get_intrinsics()),
                                        matrix_of(depth.get_extrinsics_to(color)))

    def _check_connected(self) -> None:
        devices = [(d.get_info(rs.camera_info.name), d.get_info(rs.camera_info.serial_number))
                   for d in rs.context().query_devices()]
        found = ", ".join(f"{name} (S/N {serial})" for name, serial in devices) or "none"
        if not devices or (self.serial and self.serial not in {serial for _, serial in devices}):
            wanted = f"with serial {self.serial}" if self.serial else "connected"
            raise CaptureError(f"no RealSense camera {wanted} (devices found: {found}); plug the D435 into a USB 3 "
                               "port")

    def capture(self) -> Shot:
        """One shot: (H,W,3) uint8 RGB and (H,W) float32 depth in mm (NaN missing), H,W of color,
        and the depth stream's own frame (h,w) mm before the SDK aligned it."""
        for _ in range(self.warmup_frames):
            self._wait()
        frames = self._wait()
        rgb, depth_mm = self._aligned(self._align.process(frames), "RealSense")
        return Shot(rgb, depth_mm, self._millimetres(frames.get_depth_frame()))

    def _millimetres(self, depth: rs.depth_frame) -> np.ndarray:
        """A z16 depth frame as (h,w) float32 mm, NaN where it has no depth."""
        z16 = np.asanyarray(depth.get_data())
        return np.where(z16 > 0, z16 * np.float32(self._depth_scale_mm), np.nan).astype(np.float32)

    def _aligned(self, frames: rs.composite_frame, source: object) -> tuple[np.ndarray, np.ndarray]:
        """(H,W,3) uint8 RGB and (H,W) float32 mm depth of an aligned frame set; raises naming `source`."""
        depth, color = frames.get_depth_frame(), frames.get_color_frame()
        if not depth or not color:
            raise CaptureError(f"{source}: a frame set without depth or color (the recording needs both streams)")
        return np.array(np.asanyarray(color.get_data()), dtype=np.uint8), self._millimetres(depth)

    def stream(self) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Every frame set from now on, as `capture` gives one (no warm-up): a recording's until
        it ends, a device's until the caller stops."""
        while (frames := self._next()) is not None:
            yield self._aligned(self._align.process(frames), self.playback or "RealSense")

    def _next(self) -> rs.composite_frame | None:
        """The next frame set, or None once a recording has ended: its playback says so as soon as
        no frame comes within `PLAYBACK_POLL_MS`, rather than after `timeout_ms`. Raises when no
        frame comes for `timeout_ms`."""
        waited = 0
        while waited < self.timeout_ms:
            arrived, frames = self._pipeline.try_wait_for_frames(PLAYBACK_POLL_MS)
            if arrived:
                return frames
            waited += PLAYBACK_POLL_MS
            if self._playback is not None and self._playback.current_status() == rs.playback_status.stopped:
                return None
        if self._playback is not None:
            return None  # a recording that sends nothing for timeout_ms has ended too
        raise CaptureError(f"RealSense camera lost: no frames for {self.timeout_ms} ms")

    def _wait(self) -> rs.composite_frame:
        """The next frame set of a shot; raises when none comes (the camera lost, the recording ended)."""
        frames = self._next()
        if frames is None:
            raise CaptureError(f"RealSense camera lost: the recording {self.playback} ended")
        return frames

    def close(self) -> None:
        """Stop streaming (nothing to do when it never started)."""
        try:
            self._pipeline.stop()
        except RuntimeError:
            pass
