"""What a user would try before a network: OpenCV's bilateral filter and the RealSense SDK's
own post-processing chain, on the depth registered to color or, as Intel advises, on the depth
stream's own frames before it; all on float32 depth in mm with NaN for missing."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import cv2
import numpy as np
import pyrealsense2 as rs

from depth_denoise.errors import InputError
from depth_denoise.frames import Frame
from depth_denoise.geometry import Camera, DepthStream, zero_filled
from depth_denoise.rig.realsense import intrinsics_of

logger = logging.getLogger(__name__)

#: z16 depth units of the software sensor (0.1 mm: finer than the data, so no rounding is added)
DEPTH_UNITS_M = 1e-4


def bilateral(depth: np.ndarray, diameter_px: int, sigma_depth_mm: float, sigma_space_px: float) -> np.ndarray:
    """OpenCV's bilateral filter on depth. Missing depth enters as 0, which lies so far from any
    surface in depth that it gets no weight, and stays missing."""
    valid = np.isfinite(depth)
    filtered = cv2.bilateralFilter(zero_filled(depth, valid), diameter_px, sigma_depth_mm, sigma_space_px)
    return np.where(valid, filtered, np.nan).astype(np.float32)


class RealSenseChain:
    """librealsense's recommended post-processing (depth → disparity, spatial filter, disparity →
    depth, hole filling) run on numpy frames: a software depth sensor with the camera's
    intrinsics, depth units and stereo baseline (without `stereo_baseline` the disparity
    transform silently passes depth through) emits each frame into the filters."""

    def __init__(self, camera: Camera, stereo_baseline_mm: float, spatial: dict[str, float], hole_filling: int,
                 section: str = "evaluate.baselines.realsense") -> None:
        self.camera = camera
        smoothing = rs.spatial_filter()
        for name, value in spatial.items():  # librealsense's own option names and ranges
            option = getattr(rs.option, name, None)
            if option not in smoothing.get_supported_options():
                raise InputError(f"parameter {section}.spatial: {name!r} is not an option of librealsense's spatial "
                                 "filter (e.g. filter_magnitude, filter_smooth_alpha, filter_smooth_delta, holes_fill)")
            allowed = smoothing.get_option_range(option)
            if not allowed.min <= value <= allowed.max:
                raise InputError(f"parameter {section}.spatial.{name}: {value} is outside librealsense's range "
                                 f"[{allowed.min:g}, {allowed.max:g}]")
            smoothing.set_option(option, float(value))
        self._device = rs.software_device()
        sensor = self._device.add_sensor("Depth")
        stream = rs.video_stream()
        stream.type, stream.index, stream.uid = rs.stream.depth, 0, 0
        stream.width, stream.height, stream.fps = camera.width, camera.height, 30
        stream.bpp, stream.fmt, stream.intrinsics = 2, rs.format.z16, intrinsics_of(camera)
        self._profile = sensor.add_video_stream(stream).as_video_stream_profile()
        sensor.add_read_only_option(rs.option.depth_units, DEPTH_UNITS_M)
        sensor.add_read_only_option(rs.option.stereo_baseline, float(stereo_baseline_mm))
        self._queue = rs.frame_queue(1, keep_frames=True)
        sensor.open(self._profile)
        sensor.start(self._queue)
        self._sensor, self._frame_number = sensor, 0
        self._filters = [rs.disparity_transform(True), smoothing, rs.disparity_transform(False),
                         rs.hole_filling_filter(hole_filling)]

    def __call__(self, depth: np.ndarray) -> np.ndarray:
        """The chain's output for one (H,W) depth frame (mm, NaN missing; the camera's size)."""
        if depth.shape != self.camera.shape:
            raise InputError(f"a {depth.shape} depth frame for a RealSense chain of {self.camera.shape} frames")
        z16 = np.where(np.isfinite(depth), np.round(depth * (1e-3 / DEPTH_UNITS_M)), 0)
        pixels = np.ascontiguousarray(np.clip(z16, 0, np.iinfo(np.uint16).max).astype(np.uint16))
        self._frame_number += 1
        frame = rs.software_video_frame()
        frame.pixels, frame.bpp, frame.stride = pixels, 2, 2 * self.camera.width
        frame.timestamp, frame.frame_number = float(self._frame_number), self._frame_number
        frame.domain, frame.profile, frame.depth_units = rs.timestamp_domain.system_time, self._profile, DEPTH_UNITS_M
        self._sensor.on_video_frame(frame)
        processed = self._queue.wait_for_frame(5000)
        for block in self._filters:
            processed = block.process(processed)
        out = np.asanyarray(processed.as_depth_frame().get_data()).astype(np.float32) * np.float32(DEPTH_UNITS_M * 1e3)
        return np.where(out > 0, out, np.nan).astype(np.float32)

    def close(self) -> None:
        """Stop the software sensor."""
        self._sensor.stop()
        self._sensor.close()


class NativeRealSenseChain:
    """The RealSense chain as Intel advises running it: on the depth stream's own frames, before
    their registration to color (librealsense #10078), then registered into the color view."""

    def __init__(self, stream: DepthStream, color: Camera, **chain: Any) -> None:
        self.stream, self.color = stream, color
        self.chain = RealSenseChain(stream.camera, **chain, section="evaluate.baselines.realsense_native")

    def __call__(self, frame: Frame) -> np.ndarray:
        """The frame's native depth filtered and registered: (H,W) mm in the `color` view. Where the
        filtered depth, registered, leaves a pixel empty that the frame's registered depth fills
        (a filled hole moves what lands where), that depth stands in, as for every method."""
        registered = self.stream.registered(self.chain(frame.lq_depth_native), self.color)
        return np.where(np.isfinite(registered), registered, frame.lq_depth).astype(np.float32)

    def close(self) -> None:
        self.chain.close()


#: a method of the evaluation: one frame → its (H,W) depth estimate in mm
Method = Callable[[Frame], np.ndarray]


def baselines(camera: Camera, params: dict[str, dict[str, Any]],
              lq_depth: DepthStream | None = None) -> dict[str, Method]:
    """The configured baselines by name (`evaluate.baselines`), each taking a frame of `camera`:
    `bilateral` and `realsense` filter its LQ depth; `realsense_native` filters its native LQ depth
    (of the stream `lq_depth`), left out with a warning when the frames carry none."""
    known = {"bilateral", "realsense", "realsense_native"}
    unknown = sorted(set(params) - known)
    if unknown:
        raise InputError(f"parameter evaluate.baselines: unknown baseline(s) {unknown}; known: {sorted(known)}")
    methods: dict[str, Method] = {}
    if "bilateral" in params:
        methods["bilateral"] = _OnLqDepth(partial(bilateral, **params["bilateral"]))
    if "realsense" in params:
        methods["realsense"] = _OnLqDepth(RealSenseChain(camera, **params["realsense"]))
    if "realsense_native" in params and lq_depth is None:
        logger.warning("evaluate.baselines.realsense_native left out: the frames carry no native LQ depth "
                       "(lq_depth_native, with the rig's lq_depth stream)")
    elif "realsense_native" in params:
        methods["realsense_native"] = NativeRealSenseChain(lq_depth, camera, **params["realsense_native"])
    return methods


@dataclass(frozen=True)
class _OnLqDepth:
    """A filter of depth applied to a frame's LQ depth; `close` passes to the filter."""

    filter: Callable[[np.ndarray], np.ndarray]

    def __call__(self, frame: Frame) -> np.ndarray:
        return self.filter(frame.lq_depth)

    def close(self) -> None:
        getattr(self.filter, "close", lambda: None)()

