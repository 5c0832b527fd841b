"""The align stage: each HQ frame unprojected, moved by the extrinsic, reprojected into LQ."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.frames.raw import RawFrames, RawPair, check_depth_range, load_raw_pair
from depth_denoise.frames.store import Frame, FrameStream, FrameTasks
from depth_denoise.geometry import Camera, DepthStream, overlap_box, warp_checked
from depth_denoise.parallel import Parallel
from depth_denoise.params import Section


@dataclass(frozen=True)
class AlignParams(Section):
    """`dataset.align`: the output's extent (`full` LQ image, or the `overlap` both cameras see
    at every depth in `overlap_depth_range_m`)."""

    SECTION = "dataset.align"

    output: Literal["full", "overlap"]
    overlap_depth_range_m: tuple[float, float]
    depth_range_m: tuple[float, float]  # a raw frame's median depth must lie in this range



@dataclass(frozen=True)
class Alignment:
    """How to align pairs: cameras, the HQ → LQ extrinsic (4x4, metres) and the output crop
    `box = (u0, v0, width, height)` in LQ pixels (the full image when None); with the LQ depth
    stream `lq_depth` recorded, each pair's native LQ depth is kept as it is."""

    lq: Camera
    hq: Camera
    T_lq_from_hq: np.ndarray
    box: tuple[int, int, int, int] | None = None
    depth_range_m: tuple[float, float] = (0.1, 10.0)  # plausible median depth of a raw frame
    lq_depth: DepthStream | None = None

    @classmethod
    def from_params(cls, lq: Camera, hq: Camera, T_lq_from_hq: np.ndarray, params: AlignParams,
                    lq_depth: DepthStream | None = None) -> Alignment:
        """The alignment of `params.output`: the full LQ image, or its box both cameras see."""
        box = overlap_box(hq, lq, T_lq_from_hq, params.overlap_depth_range_m) if params.output == "overlap" else None
        return cls(lq=lq, hq=hq, T_lq_from_hq=T_lq_from_hq, box=box, depth_range_m=params.depth_range_m,
                   lq_depth=lq_depth)

    @property
    def output_camera(self) -> Camera:
        """The LQ camera of the aligned frames (cropped when a box is set)."""
        return self.lq if self.box is None else self.lq.cropped(self.box)

    def align(self, pair: RawPair) -> Frame:
        """Aligned frame: LQ images (cropped) with the HQ depth and rgb rendered in the LQ view."""
        camera = self.output_camera
        hq_depth, hq_rgb = warp_checked(pair.hq_depth, self.hq, camera, self.T_lq_from_hq, pair.hq_rgb)
        u0, v0 = (0, 0) if self.box is None else self.box[:2]
        rows, cols = slice(v0, v0 + camera.height), slice(u0, u0 + camera.width)
        return Frame(
            lq_rgb=np.ascontiguousarray(pair.lq_rgb[rows, cols]),
            lq_depth=np.ascontiguousarray(pair.lq_depth[rows, cols]),
            hq_rgb=hq_rgb,
            hq_depth=hq_depth,
            lq_depth_native=pair.lq_depth_native if self.lq_depth is not None else None,
        )

    def align_file(self, path: Path) -> Frame:
        """Load, check against the cameras, and align the raw pair at `path`."""
        pair = load_raw_pair(path)
        pair.check_cameras(self.lq, self.hq, str(path), self.lq_depth)
        check_depth_range(pair, self.depth_range_m, str(path))
        return self.align(pair)


def align_store(raw_frames: RawFrames, alignment: Alignment, params: AlignParams, parallel: Parallel) -> FrameStream:
    """Every raw pair aligned, in `parallel`'s processes or cluster tasks (each writing its own
    frame); the store records the raw listing, the extrinsic and the
    parameters it was made from."""
    frame_ids = raw_frames.frame_ids
    if not frame_ids:
        raise InputError(f"{raw_frames.folder}: no raw frame pairs (<frame_id>.npz) to align")
    paths = [raw_frames.path(frame_id) for frame_id in frame_ids]
    made_from = {"raw_frames": raw_frames.digest(), "extrinsic": alignment.T_lq_from_hq.tolist(),
                 "align": asdict(params)}
    return FrameStream(frame_ids=frame_ids, lq_camera=alignment.output_camera, extrinsic=alignment.T_lq_from_hq,
                       made_from=made_from, tasks=FrameTasks(alignment.align_file, paths, parallel),
                       lq_depth=alignment.lq_depth)
