"""Capturing frame pairs with a real rig: one shot per Enter, HQ then LQ of the same static scene."""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import yaml
from tqdm.auto import tqdm

from depth_denoise.errors import CaptureError, InputError
from depth_denoise.files import atomic_file, mark_written, npz_names
from depth_denoise.frames import RawFrames, RawPair
from depth_denoise.geometry import Camera, DepthStream
from depth_denoise.rig.device import Device
from depth_denoise.rig.realsense import RealSenseCamera
from depth_denoise.rig.zivid import ZividCamera

logger = logging.getLogger(__name__)

PREVIEW_WIDTH_PX = 320


def next_ids(out: Path, count: int, calibration: bool) -> list[str]:
    """`count` frame ids after the folder's numbered ones (`00012`, or `calib_012` for
    calibration captures): a new session adds to the folder, never overwrites."""
    prefix, digits = ("calib_", 3) if calibration else ("", 5)
    numbers = [int(name[len(prefix):]) for name in npz_names(out)
               if name.startswith(prefix) and name[len(prefix):].isdigit()]
    start = max(numbers, default=-1) + 1
    return [f"{prefix}{start + k:0{digits}d}" for k in range(count)]


def capture_pairs(lq: Device, hq: Device, out: Path, count: int, calibration: bool = False,
                  wait: Callable[[str], None] = input) -> list[str]:
    """Capture `count` pairs into `out/<id>.npz` (atomically, each as soon as it is taken) with a
    preview `out/previews/<id>.png`; before each shot `wait(prompt)` (Enter). The devices'
    intrinsics (and the LQ depth stream's) go to `out.parent/rig.yml` after the first pair. A camera lost midway raises
    CaptureError; the pairs taken so far stay. Returns the ids written."""
    frames, written = RawFrames(Path(out)), []
    ids = next_ids(frames.folder, count, calibration)
    mark_written(frames.folder, "capture")
    try:
        for frame_id in tqdm(ids, desc="capture", unit="pair"):
            wait(f"[{frame_id}] arrange the scene and press Enter to capture (Ctrl-C ends the session) ")
            hq_shot = hq.capture()  # the slow, precise camera first, then the fast one
            lq_shot = lq.capture()
            pair = RawPair(lq_rgb=lq_shot.rgb, lq_depth=lq_shot.depth, hq_rgb=hq_shot.rgb, hq_depth=hq_shot.depth,
                           lq_depth_native=lq_shot.native_depth)
            pair.check_cameras(lq.camera, hq.camera, f"capture {frame_id}", lq.depth_stream)
            if not written:
                write_rig(frames.folder.parent / "rig.yml", lq.camera, hq.camera, frames.folder, lq.depth_stream)
            frames.save(frame_id, pair)
            save_preview(frames.folder / "previews" / f"{frame_id}.png", pair)
            written.append(frame_id)
    except CaptureError as error:
        raise CaptureError(f"{error} ({len(written)} pair(s) kept in {frames.folder})") from None
    finally:
        logger.info("%d pair(s) written to %s", len(written), frames.folder)
    return written


def write_rig(path: Path, lq: Camera, hq: Camera, frames: Path, lq_depth: DepthStream | None = None) -> None:
    """Write the recorded cameras (and the LQ depth stream, when it has one) to rig.yml, refusing
    when frames recorded with other cameras already lie in `frames`."""
    recorded = {"lq": lq.to_dict(), "hq": hq.to_dict()}
    if lq_depth is not None:
        recorded["lq_depth"] = lq_depth.to_dict()
    if path.exists() and npz_names(frames):
        previous = yaml.safe_load(path.read_text())
        if previous != recorded:
            raise CaptureError(f"{path} holds other cameras than the connected ones ({previous} vs {recorded}), "
                               f"and {frames} already holds frames taken with them: capture into another --out")
    with atomic_file(path) as file:
        file.write(yaml.safe_dump(recorded, sort_keys=False).encode())


def save_preview(path: Path, pair: RawPair) -> None:
    """A small PNG: LQ RGB, LQ depth, HQ RGB, HQ depth side by side (depth colored, missing black)."""
    tiles = []
    for rgb, depth in ((pair.lq_rgb, pair.lq_depth), (pair.hq_rgb, pair.hq_depth)):
        tiles += [cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), _colored(depth)]
    height = round(PREVIEW_WIDTH_PX * pair.lq_rgb.shape[0] / pair.lq_rgb.shape[1])
    strip = np.hstack([cv2.resize(tile, (PREVIEW_WIDTH_PX, height), interpolation=cv2.INTER_AREA) for tile in tiles])
    _, png = cv2.imencode(".png", strip)
    with atomic_file(path) as file:
        file.write(png.tobytes())


def _colored(depth: np.ndarray) -> np.ndarray:
    valid = np.isfinite(depth)
    low, high = np.percentile(depth[valid], [2, 98]) if valid.any() else (0.0, 1.0)
    scaled = np.clip((np.where(valid, depth, low) - low) / max(high - low, 1e-6) * 255, 0, 255).astype(np.uint8)
    colored = cv2.applyColorMap(scaled, cv2.COLORMAP_VIRIDIS)
    colored[~valid] = 0
    return colored


def capture_session(count: int, out: Path, calibration: bool, zivid_settings: Path | None,
                    serial: str | None) -> list[str]:
    """Capture `count` pairs with the RealSense (LQ) and the Zivid (HQ) into `out`, one per Enter."""
    if count < 1:
        raise InputError(f"--frames must be at least 1, got {count}")
    lq, hq = RealSenseCamera(serial=serial), ZividCamera(zivid_settings)
    try:
        lq.open()
        hq.open()
        return capture_pairs(lq, hq, out, count, calibration)
    finally:
        hq.close()
        lq.close()
