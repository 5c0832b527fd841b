"""LQ-only frames, what a robot with a D435 alone records, and the denoised frames written for them.

Input: a folder of `<id>.npz` (`lq_rgb (H,W,3) uint8`, `lq_depth (H,W)` mm, 0 or NaN invalid) or
of PNG pairs `<id>_color.png` (8-bit RGB) + `<id>_depth.png` (16-bit mm, 0 invalid), as
RealSense tools save them. Output: `<id>.npz` (`depth` float32 mm, NaN invalid; `mask` bool) and
`<id>.png` (16-bit mm, 0 invalid), the whole folder swapped in once complete.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tqdm.auto import tqdm

from depth_denoise.errors import InputError
from depth_denoise.files import (
    atomic_file,
    npz_names,
    partial_folder,
    read_names,
    replace_folder,
    save_npz_atomic,
    write_names,
)
from depth_denoise.frames.raw import checked_depth_mm, checked_rgb, read_npz

COLOR_SUFFIX, DEPTH_SUFFIX = "_color.png", "_depth.png"


@dataclass(frozen=True)
class LqFrames:
    """The LQ-only frames of a folder by id, loaded and checked one at a time."""

    folder: Path

    @property
    def frame_ids(self) -> list[str]:
        """Sorted ids of the folder's `<id>.npz` files and `<id>_color.png` / `<id>_depth.png` pairs."""
        pngs = {path.name[: -len(COLOR_SUFFIX)] for path in Path(self.folder).glob(f"*{COLOR_SUFFIX}")}
        return sorted(set(npz_names(self.folder)) | pngs)

    def load(self, frame_id: str) -> tuple[np.ndarray, np.ndarray]:
        """(rgb (H,W,3) uint8, depth (H,W) float32 mm with NaN invalid) of frame `frame_id`."""
        npz = Path(self.folder) / f"{frame_id}.npz"
        if npz.is_file():
            arrays = read_npz(npz, ("lq_rgb", "lq_depth"))
            rgb = checked_rgb(arrays["lq_rgb"], str(npz), "lq_rgb")
            depth = checked_depth_mm(arrays["lq_depth"], str(npz), "lq_depth")
        else:
            rgb, depth = _png_pair(Path(self.folder), frame_id)
        if rgb.shape[:2] != depth.shape:
            raise InputError(f"{self.folder / frame_id}: color is {rgb.shape[1]}x{rgb.shape[0]} but depth is "
                             f"{depth.shape[1]}x{depth.shape[0]}")
        return rgb, depth


def _png_pair(folder: Path, frame_id: str) -> tuple[np.ndarray, np.ndarray]:
    color_path, depth_path = folder / f"{frame_id}{COLOR_SUFFIX}", folder / f"{frame_id}{DEPTH_SUFFIX}"
    if not depth_path.is_file():
        raise InputError(f"{color_path}: no {depth_path.name} beside it")
    color = cv2.imread(str(color_path), cv2.IMREAD_COLOR)
    depth = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
    if color is None:
        raise InputError(f"{color_path}: not a readable image")
    if depth is None or depth.dtype != np.uint16 or depth.ndim != 2:
        kind = "not a readable image" if depth is None else f"{depth.dtype} with {depth.ndim} dimension(s)"
        raise InputError(f"{depth_path}: depth PNGs must be single-channel 16-bit millimetres, got {kind}")
    return np.ascontiguousarray(color[..., ::-1]), checked_depth_mm(depth, str(depth_path), "depth")


@dataclass
class DenoisedStream:
    """Denoised frames to write, lazily: (id, depth (H,W) float32 mm, mask (H,W) bool) each;
    `count` (None: unknown, e.g. a recording) for the progress bar."""

    frames: Iterable[tuple[str, np.ndarray, np.ndarray]]
    count: int | None = None


def save_denoised(folder: Path, frame_id: str, depth: np.ndarray, mask: np.ndarray) -> None:
    """`<frame_id>.npz` (depth float32 mm, mask) and `<frame_id>.png` (16-bit mm, 0 invalid) in
    `folder`, each written atomically."""
    save_npz_atomic(folder / f"{frame_id}.npz", {"depth": depth.astype(np.float32), "mask": mask})
    millimetres = np.clip(np.nan_to_num(np.rint(depth), nan=0.0), 0, np.iinfo(np.uint16).max).astype(np.uint16)
    encoded, png = cv2.imencode(".png", millimetres)
    if not encoded:
        raise InputError(f"{folder / frame_id}.png: OpenCV could not encode the denoised depth")
    with atomic_file(folder / f"{frame_id}.png") as file:
        file.write(png.tobytes())


NO_LQ_FRAMES = "no LQ frames (<id>.npz or <id>_color.png + <id>_depth.png)"


class DenoisedFolder:
    """A folder that `depth-denoise predict` writes into frame by frame (each file atomically),
    beside whatever else it holds: a file already there is replaced only when predict wrote it
    (listed in the folder's `MANIFEST`), or with `overwrite`. The folder is made at the first frame."""

    MANIFEST = ".depth_denoise_predict"  # the names of the files predict wrote here, one a line

    def __init__(self, folder: Path, overwrite: bool = False) -> None:
        self.folder, self.overwrite = Path(folder), overwrite
        if self.folder.exists() and not self.folder.is_dir():
            raise InputError(f"{self.folder}: --out must be a folder, and this is a file")
        self.ours = read_names(self.folder / self.MANIFEST)

    def save(self, frame_id: str, depth: np.ndarray, mask: np.ndarray) -> None:
        """`save_denoised` into the folder, after listing its files in the manifest (so that a
        kill between the two never leaves a file of ours that a rerun would refuse)."""
        names = {f"{frame_id}.npz", f"{frame_id}.png"}
        taken = sorted(name for name in names - self.ours if (self.folder / name).exists())
        if taken and not self.overwrite:
            raise InputError(f"{self.folder / taken[0]} is not a file predict wrote: refusing to replace it "
                             "(--overwrite replaces it)")
        if not names <= self.ours:
            self.ours |= names
            write_names(self.folder / self.MANIFEST, self.ours)
        save_denoised(self.folder, frame_id, depth, mask)


def write_denoised(folder: Path, stream: DenoisedStream) -> None:
    """`save_denoised` of every frame as the folder's whole content, swapped in once complete."""
    folder = Path(folder)
    partial = partial_folder(folder)
    partial.mkdir()
    written = 0
    for frame_id, depth, mask in tqdm(stream.frames, total=stream.count, desc=folder.name, unit="frame"):
        save_denoised(partial, frame_id, depth, mask)
        written += 1
    if not written:
        raise InputError(f"{folder}: no frame to write")
    replace_folder(partial, folder)
