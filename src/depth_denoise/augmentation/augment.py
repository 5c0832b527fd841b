"""Augmentation in 3D: random rigid motions of a frame's point clouds, reprojected into the LQ view.

Image-space augmentation (crops, flips) would falsify the depth values. Instead the LQ cloud and
the aligned HQ cloud of a pair are moved by the same random rigid transform, about the objects'
centroid, and rendered back into the LQ camera with the z-buffer; the mask travels with the
points (a fourth color channel).
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.frames.provenance import check_made_from, check_split_of, split_digest
from depth_denoise.frames.store import Frame, FrameStore, FrameStream, FrameTasks
from depth_denoise.geometry import (
    Camera,
    check_image_scale,
    objects_box,
    rescale,
    rotation_xyz,
    unproject,
    valid_depth,
    warp_within,
)
from depth_denoise.parallel import Parallel
from depth_denoise.params import Section, number

logger = logging.getLogger(__name__)

AUGMENTED_TAG = "_aug"  # augmentation k of frame <id> is <id>_aug<k>
MASK_FLAG, LQ_DEPTH_FLAG, LQ_MASK_FLAG, HQ_MASK_FLAG = 1, 2, 4, 8  # bits of the 4th color channel that travels
                                                                  # with the points


@dataclass(frozen=True)
class AugmentParams(Section):
    """`dataset.augment`: K augmentations per training pair, their bounds, and the resampling rule."""

    SECTION = "dataset.augment"

    num_augmentations: int = number(minimum=0)
    max_rotation_deg: float = number(minimum=0)  # about each axis, uniform in ±
    max_translation_m: float = number(minimum=0)  # along each axis, uniform in ±
    # of the source's object pixels, else the motion is drawn again
    min_visible_fraction: float = number(minimum=0)
    max_tries: int = number(minimum=1)
    # pixels around the objects that move with them; None: the whole frame
    context_px: int | None = number(minimum=0)
    # stored depth rounded to multiples of these (None: as computed)
    lq_depth_step_mm: float | None = number(above=0)
    hq_depth_step_mm: float | None = number(above=0)
    seed: int



def augmented_id(source_id: str, k: int) -> str:
    """The frame id of augmentation `k` of `source_id`: `<source_id>_aug<k>`, the source itself for k = 0."""
    return f"{source_id}{AUGMENTED_TAG}{k}" if k else source_id


def source_id(frame_id: str) -> str:
    """The source frame id of an augmented store's frame id (`augmented_id`'s inverse)."""
    return frame_id.split(AUGMENTED_TAG)[0]


def sample_transform(rng: np.random.Generator, centre: np.ndarray, params: AugmentParams) -> np.ndarray:
    """A random rigid 4x4 transform (LQ camera frame, metres): rotation by angles uniform in
    ±max_rotation_deg about each axis through `centre` (3,), then a translation uniform in the
    ball of radius max_translation_m (the paper: at most 10 cm)."""
    angles = np.radians(rng.uniform(-params.max_rotation_deg, params.max_rotation_deg, 3))
    direction = rng.standard_normal(3)
    radius = params.max_translation_m * rng.random() ** (1 / 3)  # uniform in the ball's volume
    translation = radius * direction / max(np.linalg.norm(direction), 1e-12)
    T = np.eye(4)
    T[:3, :3] = rotation_xyz(angles)
    T[:3, 3] = centre - T[:3, :3] @ centre + translation
    return T


@dataclass(frozen=True)
class Source:
    """A training pair prepared once for all its K augmentations (`prepare_source`)."""

    frame: Frame  # at the network's scale: augmentation 0
    camera: Camera  # the LQ camera at that scale
    box: tuple[int, int, int, int]  # (u0, v0, width, height): the pixels that move
    lq_depth: np.ndarray  # (h,w) float32 mm of the box: LQ depth, the aligned HQ depth where it has none
    lq_colors: np.ndarray  # (h,w,4) uint8: LQ RGB and the flags (MASK_FLAG, LQ_DEPTH_FLAG, LQ_MASK_FLAG)
    hq_depth: np.ndarray  # (h,w) float32 mm of the box
    hq_colors: np.ndarray  # (h,w,4) uint8: HQ RGB and MASK_FLAG
    centre: np.ndarray  # (3,) metres: the objects' centroid, which the motions turn about


def scale_frame(frame: Frame, scale: float) -> Frame:
    """Every array of `frame` resized by `scale` as the network's input is (`rescale`)."""
    return Frame(**{key: rescale(values, scale) for key, values in frame.arrays().items()})


def prepare_source(frame: Frame, camera: Camera, scale: float = 1.0, context_px: int | None = None) -> Source:
    """`frame` (of `camera`) at the network's `scale`, with what moves: the objects and
    `context_px` (full-size) pixels around them, or the whole frame when None. The LQ RGB of
    pixels without LQ depth travels on the aligned HQ depth there (the LQ depth stays missing),
    so augmented frames keep their color as test frames do."""
    frame, camera = scale_frame(frame, scale), camera.scaled(scale)
    box = (0, 0, camera.width, camera.height) if context_px is None or not frame.mask.any() \
        else objects_box(frame.mask, round(context_px * scale))
    u0, v0, width, height = box
    crop = (slice(v0, v0 + height), slice(u0, u0 + width))
    lq_valid = valid_depth(frame.lq_depth[crop])
    lq_flags = frame.mask[crop] * MASK_FLAG + lq_valid * LQ_DEPTH_FLAG
    if frame.lq_mask is not None:
        lq_flags = lq_flags + frame.lq_mask[crop] * LQ_MASK_FLAG

    def colors(rgb: np.ndarray, flags: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.dstack([rgb[crop], flags.astype(np.uint8)]))

    return Source(frame=frame, camera=camera, box=box,
                  lq_depth=np.where(lq_valid, frame.lq_depth[crop], frame.hq_depth[crop]).astype(np.float32),
                  lq_colors=colors(frame.lq_rgb, lq_flags),
                  hq_depth=np.ascontiguousarray(frame.hq_depth[crop]),
                  hq_colors=colors(frame.hq_rgb, frame.mask[crop] * MASK_FLAG
                                   + (0 if frame.hq_mask is None else frame.hq_mask[crop] * HQ_MASK_FLAG)),
                  centre=objects_centre(frame, camera))


def augment_frame(source: Source, T: np.ndarray) -> Frame:
    """The source moved by the rigid T (4x4, LQ camera frame, metres): both clouds and the mask
    reprojected into the source's camera (`warp_within`: no splatting holes where the objects
    come nearer). Pixels no point covers are empty (NaN depth, 0 rgb)."""
    crop_camera = source.camera.cropped(source.box)
    lq_depth, lq_colors = warp_within(source.lq_depth, crop_camera, source.camera, T, source.lq_colors)
    hq_depth, hq_colors = warp_within(source.hq_depth, crop_camera, source.camera, T, source.hq_colors)
    lq_depth[(lq_colors[..., 3] & LQ_DEPTH_FLAG) == 0] = np.nan  # carried color only: no LQ depth there
    return Frame(lq_rgb=np.ascontiguousarray(lq_colors[..., :3]), lq_depth=lq_depth,
                 hq_rgb=np.ascontiguousarray(hq_colors[..., :3]), hq_depth=hq_depth,
                 mask=((lq_colors[..., 3] | hq_colors[..., 3]) & MASK_FLAG) > 0,
                 lq_mask=None if source.frame.lq_mask is None else (lq_colors[..., 3] & LQ_MASK_FLAG) > 0,
                 hq_mask=None if source.frame.hq_mask is None else (hq_colors[..., 3] & HQ_MASK_FLAG) > 0)


def quantize(depth: np.ndarray, step_mm: float | None) -> np.ndarray:
    """Depth (H,W) mm rounded to multiples of `step_mm` (NaN stays NaN), as is for None: the
    stored augmentations keep no more digits than the cameras measure, so they compress."""
    return depth if step_mm is None else (np.round(depth / step_mm) * step_mm).astype(np.float32)


def objects_centre(frame: Frame, camera: Camera) -> np.ndarray:
    """The centroid (3,) metres of the masked HQ points (LQ ones where the HQ has none)."""
    for depth in (frame.hq_depth, frame.lq_depth):
        inside = np.where(frame.mask & valid_depth(depth), depth, np.nan).astype(np.float32)
        points, _ = unproject(inside, camera)
        if len(points):
            return points.mean(axis=0)
    raise InputError("the frame's mask holds no point with depth: it cannot be augmented")


@lru_cache(maxsize=2)
def _source(store: FrameStore, index: int, scale: float, context_px: int | None) -> Source:
    """Frame `index` of `store` prepared, cached: a process makes all the augmentations of a
    source it is given from one read (tasks come in source order)."""
    return prepare_source(store.read(index, native=False), store.lq_camera, scale, context_px)


@dataclass(frozen=True)
class Augmenter:
    """Augmentation `k` (1..K) of source frame `index` of a masked store at the network's
    `image_scale` (`k = 0`: the source itself, scaled); seeded by (seed, index, k), so results do
    not depend on the order or the workers."""

    store: FrameStore
    params: AugmentParams
    image_scale: float = 1.0

    def __call__(self, task: tuple[int, int]) -> tuple[Frame, bool]:
        """(frame, True), or (the source, False) when every draw moved the objects out of view."""
        frame, moved = self._draw(*task)
        return replace(frame, lq_depth=quantize(frame.lq_depth, self.params.lq_depth_step_mm),
                       hq_depth=quantize(frame.hq_depth, self.params.hq_depth_step_mm)), moved

    def _draw(self, index: int, k: int) -> tuple[Frame, bool]:
        source = _source(self.store, index, self.image_scale, self.params.context_px)
        if k == 0:
            return source.frame, True
        rng = np.random.default_rng([self.params.seed, index, k])
        needed = self.params.min_visible_fraction * source.frame.mask.sum()
        for _ in range(self.params.max_tries):
            augmented = augment_frame(source, sample_transform(rng, source.centre, self.params))
            if augmented.mask.sum() >= needed:
                return augmented, True
        return source.frame, False

    @classmethod
    def from_store(cls, augmented: FrameStore, masked: FrameStore) -> Augmenter:
        """The augmenter that made (or, online, stands for) the `augmented` store from `masked`."""
        made_from = augmented.made_from
        check_made_from(made_from.get("masked_store"), masked.store_id, f"{augmented.path} against {masked.path}",
                        "augment")
        return cls(masked, AugmentParams(**made_from["augment"]), made_from["image_scale"])

    def tasks(self, source_ids: list[str]) -> list[tuple[int, int]]:
        """(index, k) of each of `source_ids` in the store and each of its K augmentations."""
        return [(self.store.index(frame_id), k) for frame_id in source_ids
                for k in range(self.params.num_augmentations + 1)]


@dataclass(frozen=True)
class _AugmentedFrame:
    """`Augmenter` for a frame store's task, which returns the frame alone: it warns itself."""

    augmenter: Augmenter

    def __call__(self, task: tuple[int, int]) -> Frame:
        frame, moved = self.augmenter(task)
        if not moved:
            logger.warning("%s: every draw of %d moved the objects out of view; the source is used as is",
                           augmented_id(self.augmenter.store.frame_ids[task[0]], task[1]),
                           self.augmenter.params.max_tries)
        return frame


def augment_store(masked: FrameStore, split: dict[str, Any], params: AugmentParams, image_scale: float,
                  online: bool, parallel: Parallel) -> FrameStream:
    """Each training pair of `split` and K random rigid motions of it in 3D at the network's
    `image_scale` (the camera scaled so), in `parallel`'s processes or cluster tasks, streamed in
    order as `<id>` and `<id>_aug<k>`; validation and test frames never enter it. `online`: no
    frames, only what they are made from, for the training's loader to draw them from the masked
    store (`Augmenter.from_store`). The split must be of this masked store; the result records both."""
    check_image_scale(image_scale)
    check_split_of(split, masked)
    augmenter = Augmenter(masked, params, image_scale)
    tasks = [] if online else augmenter.tasks(split["train"])
    made_from = {"masked_store": masked.store_id, "split": split_digest(split), "augment": asdict(params),
                 "image_scale": image_scale, "online": online}
    return FrameStream(frame_ids=[augmented_id(masked.frame_ids[index], k) for index, k in tasks],
                       lq_camera=masked.lq_camera.scaled(image_scale), extrinsic=masked.extrinsic,
                       with_mask=True, with_lq_mask=masked.has_lq_mask, with_hq_mask=masked.has_hq_mask,
                       made_from=made_from,
                       tasks=FrameTasks(_AugmentedFrame(augmenter), tasks, parallel))
