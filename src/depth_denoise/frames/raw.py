"""Raw frame pairs on disk: `data/01_raw/frames/<frame_id>.npz` (DESIGN.md data contract)."""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.files import npz_names, save_npz_atomic
from depth_denoise.frames.provenance import digest
from depth_denoise.frames.store import NATIVE_KEY  # optional: the LQ depth before its registration to color
from depth_denoise.geometry import Camera, DepthStream

RAW_KEYS = ("lq_rgb", "lq_depth", "hq_rgb", "hq_depth")
UNSEEN_PREFIX = "unseen_"  # frame ids of scenes made only of objects no other frame holds (split test_unseen)
ORIGINAL_KEYS = {"rs_rgb": "lq_rgb", "rs_depth": "lq_depth", "zv_rgb": "hq_rgb", "zv_depth": "hq_depth"}


@dataclass(frozen=True)
class RawPair:
    """One LQ/HQ capture: rgb (H,W,3) uint8, depth (H,W) float32 mm with NaN for invalid, and
    optionally the LQ depth as its depth imager streamed it, before the registration to color
    (h,w) float32 mm."""

    lq_rgb: np.ndarray
    lq_depth: np.ndarray
    hq_rgb: np.ndarray
    hq_depth: np.ndarray
    lq_depth_native: np.ndarray | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The pair by data-contract key (`lq_depth_native` only when present)."""
        native = {} if self.lq_depth_native is None else {NATIVE_KEY: self.lq_depth_native}
        return {key: getattr(self, key) for key in RAW_KEYS} | native

    def check_cameras(self, lq: Camera, hq: Camera, source: str, lq_depth: DepthStream | None = None) -> None:
        """Raise naming `source` when an image's shape disagrees with its camera, or when the rig
        records the LQ depth stream (`lq_depth`) and the pair lacks its native depth or disagrees."""
        if lq_depth is not None and self.lq_depth_native is None:
            raise InputError(f"{source}: no {NATIVE_KEY}, but the rig records the LQ depth stream (rig.yml "
                             "lq_depth): every pair needs it, or remove lq_depth from rig.yml")
        expected = [("lq_rgb", lq, "rig.lq"), ("lq_depth", lq, "rig.lq"), ("hq_rgb", hq, "rig.hq"),
                    ("hq_depth", hq, "rig.hq")]
        if lq_depth is not None:
            expected.append((NATIVE_KEY, lq_depth.camera, "rig lq_depth.camera"))
        for key, camera, name in expected:
            height, width = getattr(self, key).shape[:2]
            if (height, width) != camera.shape:
                raise InputError(f"{source}: {key} is {width}x{height} but {name} is {camera.width}x{camera.height} "
                                 "(width x height)")


def checked_depth_mm(depth: np.ndarray, source: str, key: str) -> np.ndarray:
    """(H,W) float32 mm with NaN for invalid (raw captures may use 0)."""
    if depth.ndim != 2:
        raise InputError(f"{source}: {key} must be (H,W), got shape {depth.shape}")
    if depth.dtype.kind not in "iuf" or (depth.dtype.kind in "iu" and depth.dtype.itemsize < 2):
        raise InputError(f"{source}: {key} is {depth.dtype}: depth must be float or 16-bit (or wider) integer "
                         "millimetres (8 bits wrap at 255 mm)")
    depth = depth.astype(np.float32)
    if (depth < 0).any():
        raise InputError(f"{source}: {key} has negative depth (down to {np.nanmin(depth):.4g}): depth must be "
                         "millimetres, with 0 or NaN for invalid")
    depth[~(depth > 0)] = np.nan
    return depth


def check_depth_range(pair: RawPair, depth_range_m: tuple[float, float], source: str) -> None:
    """Raise naming `source` when a depth image's median lies outside `depth_range_m` (metres):
    depth saved in metres or micrometres instead of millimetres. Images without depth pass."""
    low, high = depth_range_m
    for key in ("lq_depth", "hq_depth"):
        depth = getattr(pair, key)
        valid = depth[np.isfinite(depth)]
        if valid.size and not low <= np.median(valid) / 1000.0 <= high:
            raise InputError(f"{source}: {key} has median {np.median(valid):.4g}, outside dataset.align."
                             f"depth_range_m [{low}, {high}] m once read as millimetres: is it in metres or "
                             "micrometres?")


def checked_rgb(rgb: np.ndarray, source: str, key: str) -> np.ndarray:
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise InputError(f"{source}: {key} must be (H,W,3) uint8, got shape {rgb.shape} {rgb.dtype}")
    return rgb


def _checked_pair(arrays: dict[str, np.ndarray], source: str) -> RawPair:
    for kind in ("lq", "hq"):
        rgb, depth = arrays[f"{kind}_rgb"], arrays[f"{kind}_depth"]
        if rgb.shape[:2] != depth.shape[:2]:
            raise InputError(f"{source}: {kind}_rgb is {rgb.shape[:2]} but {kind}_depth is {depth.shape[:2]}")
    return RawPair(
        lq_rgb=checked_rgb(arrays["lq_rgb"], source, "lq_rgb"),
        lq_depth=checked_depth_mm(arrays["lq_depth"], source, "lq_depth"),
        hq_rgb=checked_rgb(arrays["hq_rgb"], source, "hq_rgb"),
        hq_depth=checked_depth_mm(arrays["hq_depth"], source, "hq_depth"),
        lq_depth_native=checked_depth_mm(arrays[NATIVE_KEY], source, NATIVE_KEY) if NATIVE_KEY in arrays else None,
    )


def read_npz(path: Path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    try:
        with np.load(path) as npz:
            arrays = {key: npz[key] for key in npz.files}
    except (OSError, EOFError, ValueError, zipfile.BadZipFile) as error:
        raise InputError(f"{path}: not a readable .npz file ({error})") from None
    missing = [key for key in keys if key not in arrays]
    if missing:
        raise InputError(f"{path}: missing key(s) {', '.join(missing)} (has {', '.join(arrays) or 'none'})")
    return arrays


def load_raw_pair(path: Path) -> RawPair:
    """Read a raw pair; depth 0 or NaN becomes NaN, depth in mm."""
    return _checked_pair(read_npz(Path(path), RAW_KEYS), str(path))


def load_original_pair(path: Path) -> RawPair:
    """Read a file of the original project (`rs_rgb, rs_depth, zv_rgb, zv_depth`, BGR colors)."""
    arrays = read_npz(Path(path), tuple(ORIGINAL_KEYS))
    renamed = {ours: arrays[theirs] for theirs, ours in ORIGINAL_KEYS.items()}
    for key in ("lq_rgb", "hq_rgb"):
        renamed[key] = np.ascontiguousarray(checked_rgb(renamed[key], str(path), key)[..., ::-1])
    return _checked_pair(renamed, str(path))


def save_raw_pair(path: Path, pair: RawPair) -> None:
    """Write a raw pair in the data contract's keys, atomically."""
    save_npz_atomic(path, pair.arrays())


@dataclass(frozen=True)
class RawFrames:
    """The raw pairs of a folder, by frame id (file stem), loaded one at a time."""

    folder: Path

    @property
    def frame_ids(self) -> list[str]:
        """Sorted ids of the folder's `<id>.npz` files (hidden temporaries skipped)."""
        return npz_names(self.folder)

    def path(self, frame_id: str) -> Path:
        return self.folder / f"{frame_id}.npz"

    def digest(self) -> str:
        """A hash of the folder's listing (frame ids and file sizes): what a store made from it records."""
        return digest([(frame_id, self.path(frame_id).stat().st_size) for frame_id in self.frame_ids])

    def load(self, frame_id: str) -> RawPair:
        return load_raw_pair(self.path(frame_id))

    def save(self, frame_id: str, pair: RawPair) -> None:
        save_raw_pair(self.path(frame_id), pair)


class NpzFolder:
    """The `.npz` files of a folder by name (e.g. the simulated ground truth), each loaded when
    asked for."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)

    @property
    def names(self) -> list[str]:
        return npz_names(self.folder)

    def load(self, name: str) -> dict[str, np.ndarray]:
        with np.load(self.folder / f"{name}.npz") as npz:
            return {key: npz[key] for key in npz.files}
