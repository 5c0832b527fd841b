"""Frame stores: zarr v3 groups of aligned frame pairs, one chunk per frame (DESIGN.md).

Arrays `lq_rgb (N,H,W,3) uint8`, `lq_depth (N,H,W) float32`, `hq_rgb`, `hq_depth` (HQ aligned into
the LQ view, mm, NaN invalid) and optionally `mask (N,H,W) bool`, the HQ-derived `hq_mask` it was
refined from, the LQ-only `lq_mask` and
`lq_depth_native (N,h,w) float32` (the LQ depth before its registration to color, with the attr
`lq_depth`: its stream's camera and extrinsic); group attrs `frame_ids`, `lq_camera` and
`extrinsic`, and with masks `empty_frames` (ids whose mask is all false: no object found, left
out of training). A store is written under a temporary name and renamed when complete,
so a killed run never leaves a store that looks finished.
"""

from __future__ import annotations

import asyncio
import logging
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import fsspec
import numpy as np
import zarr
import zarr.api.asynchronous
from tqdm.auto import tqdm
from zarr.codecs import BloscCodec
from zarr.core.sync import sync

from depth_denoise.errors import InputError
from depth_denoise.files import partial_folder, replace_folder
from depth_denoise.frames.provenance import digest
from depth_denoise.geometry import Camera, DepthStream
from depth_denoise.parallel import Parallel

logger = logging.getLogger(__name__)

DEPTH_KEYS = ("lq_depth", "hq_depth")
NATIVE_KEY = "lq_depth_native"
# Blosc Zstd level 2 with byte shuffle: a full-size masked frame in 2.8 MB where LZ4 took 4.4 MB,
# an augmented 960x540 pair in 0.90 MB and 18 ms (level 3: 0.84 MB, 37 ms; LZ4: 1.8 MB); the
# workers compress (FrameTasks), and at the paper's scale both bounds bind (bench/paper_scale.py)
COMPRESSOR = BloscCodec(cname="zstd", clevel=2, shuffle="shuffle")
# every chunk is written, without first comparing it with the fill value (a quarter of a frame's
# write time): frames are rarely empty
WRITE_CONFIG = {"array.write_empty_chunks": True}
RGB_KEYS = ("lq_rgb", "hq_rgb")


@dataclass(frozen=True)
class Frame:
    """One aligned pair in the LQ view: rgb (H,W,3) uint8, depth (H,W) float32 mm, mask (H,W) bool."""

    lq_rgb: np.ndarray
    lq_depth: np.ndarray
    hq_rgb: np.ndarray
    hq_depth: np.ndarray
    mask: np.ndarray | None = None
    lq_mask: np.ndarray | None = None  # the objects by the LQ frame alone (masking/lq_mask.py)
    hq_mask: np.ndarray | None = None  # the objects by the HQ frame, before `mask`'s LQ refinement
    lq_depth_native: np.ndarray | None = None  # (h,w) mm: the LQ depth before its registration to color

    def arrays(self) -> dict[str, np.ndarray]:
        """The frame's arrays by store key (the optional ones only when present)."""
        arrays = {key: getattr(self, key) for key in (*RGB_KEYS, *DEPTH_KEYS)}
        for key in ("mask", "hq_mask", "lq_mask", NATIVE_KEY):
            if getattr(self, key) is not None:
                arrays[key] = getattr(self, key)
        return arrays


@dataclass(frozen=True)
class FrameTasks:
    """The per-frame work of a stream: `function(items[i])` makes frame i, in `parallel`'s worker
    processes or cluster tasks (`function` and the items must pickle), each of which compresses
    and writes its own frame's chunks: the writing process only collects their reports."""

    function: Callable[[Any], Frame]
    items: list[Any]
    parallel: Parallel


@dataclass
class FrameStream:
    """Frames to be written in `frame_ids` order, produced lazily (one in memory at a time) by
    `frames` in this process, or else by `tasks`."""

    frame_ids: list[str]
    lq_camera: Camera
    extrinsic: np.ndarray
    frames: Iterable[Frame] | None = None
    with_mask: bool = False
    with_lq_mask: bool = False
    with_hq_mask: bool = False
    made_from: dict[str, Any] = field(default_factory=dict)  # input ids and parameters (provenance)
    tasks: FrameTasks | None = None
    lq_depth: DepthStream | None = None  # the store keeps each frame's `lq_depth_native` of this stream

    def __post_init__(self) -> None:
        if (self.frames is None) == (self.tasks is None):
            raise ValueError("a frame stream has either frames or tasks")


@dataclass(frozen=True)
class FrameReport:
    """What the writer logs of a written frame: depth keys without any valid pixel, empty mask."""

    invalid_keys: tuple[str, ...]
    empty_mask: bool


def _check_frame(path: Path | str, frame_id: str, frame: Frame,
                 shapes: dict[str, tuple[int, ...]]) -> tuple[dict[str, np.ndarray], FrameReport]:
    """The arrays of `frame` for a store at `path` of per-frame `shapes` and its report; raises
    on a mismatch."""
    arrays = frame.arrays()
    if set(arrays) != set(shapes):
        raise InputError(f"{path}: frame {frame_id} has {', '.join(sorted(set(arrays) - set(shapes))) or 'no'} "
                         f"extra and lacks {', '.join(sorted(set(shapes) - set(arrays))) or 'no'} arrays of the "
                         f"store's ({', '.join(shapes)})")
    for key, values in arrays.items():
        if values.shape != shapes[key]:
            raise InputError(f"{path}: frame {frame_id} {key} has shape {values.shape}, the store expects "
                             f"{shapes[key]}")
    invalid = tuple(key for key in DEPTH_KEYS if arrays[key].size and not np.isfinite(arrays[key]).any())
    return arrays, FrameReport(invalid, "mask" in shapes and not frame.mask.any())


@dataclass(frozen=True)
class _FrameWriter:
    """Makes frame `index` (named `frame_id`) of `function(item)`, checks it for the store at
    `path` and writes its chunks into `target`, the store being built: in a worker process, a
    cluster task or this process alike."""

    function: Callable[[Any], Frame]
    path: Path | str
    target: Path | str
    shapes: dict[str, tuple[int, ...]]

    def __call__(self, task: tuple[int, str, Any]) -> FrameReport:
        index, frame_id, item = task
        arrays, report = _check_frame(self.path, frame_id, self.function(item), self.shapes)
        sync(_write_frame(self.target, index, arrays))  # on zarr's own loop, where its filesystems live
        return report


def _as_is(frame: Frame) -> Frame:
    """A frame of a stream's `frames`, made already."""
    return frame


def _numbered(path: Path | str, ids: list[str], items: Iterable[Any]) -> Iterator[tuple[int, str, Any]]:
    """(index, frame id, item) of each item; raises when there are more items than ids."""
    for index, item in enumerate(items):
        if index >= len(ids):
            raise InputError(f"{path}: the stream yields more frames than its {len(ids)} ids")
        yield index, ids[index], item


async def _write_frame(path: Path | str, index: int, arrays: dict[str, np.ndarray]) -> None:
    """Write frame `index`'s arrays into the store at `path` at once: zarr's async API overlaps
    their compression and file writes (a third faster than one after the other)."""
    with zarr.config.set(WRITE_CONFIG):
        group = await zarr.api.asynchronous.open_group(path, mode="r+", zarr_format=3)
        stored = await asyncio.gather(*(group.getitem(key) for key in arrays))
    await asyncio.gather(*(array.setitem(index, values) for array, values in zip(stored, arrays.values(),
                                                                                   strict=True)))


def _create_arrays(group: zarr.Group, count: int, stream: FrameStream) -> dict[str, zarr.Array]:
    height, width = stream.lq_camera.shape
    specs = {key: ((count, height, width, 3), "uint8", 0) for key in RGB_KEYS}
    specs |= {key: ((count, height, width), "float32", np.nan) for key in DEPTH_KEYS}
    if stream.with_mask:
        specs["mask"] = ((count, height, width), "bool", False)
    for key, wanted in (("hq_mask", stream.with_hq_mask), ("lq_mask", stream.with_lq_mask)):
        if wanted:
            specs[key] = ((count, height, width), "bool", False)
    if stream.lq_depth is not None:
        specs[NATIVE_KEY] = ((count, *stream.lq_depth.camera.shape), "float32", np.nan)
    return {
        key: group.create_array(key, shape=shape, chunks=(1, *shape[1:]), dtype=dtype, fill_value=fill,
                                compressors=COMPRESSOR)
        for key, (shape, dtype, fill) in specs.items()
    }


def is_url(location: Path | str) -> bool:
    """Whether a store location is an fsspec URL (`s3://bucket/frames.zarr`), not a local path."""
    return "://" in str(location)


def store_location(location: Path | str) -> Path | str:
    """A local store path as a Path, an fsspec URL as itself."""
    return str(location) if is_url(location) else Path(location)


def store_exists(location: Path | str) -> bool:
    """Whether a zarr group lies at `location` (a local path or an fsspec URL)."""
    if not is_url(location):
        return (Path(location) / "zarr.json").is_file()
    filesystem, root = fsspec.core.url_to_fs(str(location))
    return filesystem.exists(f"{root.rstrip('/')}/zarr.json")


#: by protocol, the filesystem options that make `check_reachable` give up on an endpoint that
#: does not answer at once (botocore alone retries a refused connection for about half a minute)
FAIL_FAST = {"s3": {"config_kwargs": {"retries": {"max_attempts": 1}}}}


def check_reachable(url: str, name: str) -> None:
    """Raise one line naming the catalog entry `name` and `url` when the object store behind an
    fsspec URL cannot be reached or refuses the credentials (s3fs reads them from the
    environment: AWS_ACCESS_KEY_ID, AWS_SECRET_ACCESS_KEY, AWS_ENDPOINT_URL, or ~/.aws)."""
    protocol = fsspec.core.split_protocol(url)[0]
    try:  # this environment's credentials
        filesystem, root = fsspec.core.url_to_fs(url, skip_instance_cache=True, **FAIL_FAST.get(protocol, {}))
        bucket = root.split("/", 1)[0]
        if not filesystem.exists(bucket):
            raise FileNotFoundError(f"no bucket {bucket!r}")
        filesystem.ls(bucket, refresh=True)  # a listing needs the credentials an existence check may not
    except Exception as error:  # botocore, aiohttp and OS errors alike: the store is out of reach
        reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise InputError(f"catalog {name}: cannot reach {url} ({reason}); check the filepath and the credentials "
                         "in the environment (AWS_ACCESS_KEY_ID, AWS_SECRET_ACCESS_KEY, AWS_ENDPOINT_URL)") from None


def write_frame_store(path: Path | str, stream: FrameStream) -> None:
    """Write every frame of `stream` to the store at `path`, replacing it only once complete. A
    local store is built in a hidden sibling and renamed into place; an fsspec URL (object
    stores cannot rename) is written in place, and is complete once its attrs name its frames,
    which are written last (`FrameStore` refuses it before)."""
    path = store_location(path)
    partial = path if is_url(path) else partial_folder(path)
    group = zarr.open_group(partial, mode="w", zarr_format=3)
    arrays = _create_arrays(group, len(stream.frame_ids), stream)
    shapes = {key: array.shape[1:] for key, array in arrays.items()}
    ids = stream.frame_ids
    if stream.tasks is not None:
        if len(stream.tasks.items) != len(ids):
            raise InputError(f"{path}: {len(stream.tasks.items)} tasks for {len(ids)} frame ids")
        function, items, run = stream.tasks.function, stream.tasks.items, stream.tasks.parallel.map
    else:
        function, items, run = _as_is, stream.frames, map
    writer = _FrameWriter(function, path, partial, shapes)
    reports = run(writer, _numbered(path, ids, items))
    written, empty = 0, []
    name = str(path).rstrip("/").rsplit("/", 1)[-1]  # frames.zarr, of a path or a URL
    for index, report in enumerate(tqdm(reports, total=len(ids), desc=name, unit="frame")):
        for key in report.invalid_keys:
            logger.warning("Frame %s: no valid %s; it is left out of the split", ids[index], key)
        if report.empty_mask:
            logger.warning("Frame %s: no object found, its mask is empty (left out of training)", ids[index])
            empty.append(ids[index])
        written += 1
    if written != len(stream.frame_ids):
        raise InputError(f"{path}: the stream yielded {written} frames for {len(stream.frame_ids)} ids")
    group.attrs.update({
        "frame_ids": list(stream.frame_ids),
        "lq_camera": stream.lq_camera.to_dict(),
        "extrinsic": np.asarray(stream.extrinsic, dtype=float).tolist(),
        **({} if stream.lq_depth is None else {"lq_depth": stream.lq_depth.to_dict()}),
        **({"empty_frames": empty} if stream.with_mask else {}),
        "made_from": stream.made_from,
        "store_id": digest({"frame_ids": list(stream.frame_ids), "made_from": stream.made_from}),
    })
    if not is_url(path):
        replace_folder(partial, path)
    logger.info("Wrote %d frames to %s", written, path)


def _identity(path: Path | str) -> tuple[int, int] | None:
    """(device, inode) of a local store's folder: a store renamed into place is another folder
    (None for a URL or a missing folder)."""
    if is_url(path):
        return None
    try:
        status = os.stat(path)
    except FileNotFoundError:
        return None
    return status.st_dev, status.st_ino


class FrameStore:
    """A finished frame store opened read-only; frames are read lazily, one chunk each. It
    pickles as its path and attrs (the zarr handle is reopened on first use), so worker
    processes and data loaders take the store itself."""

    def __init__(self, path: Path | str) -> None:
        self.path = store_location(path)
        if not store_exists(self.path):
            raise FileNotFoundError(f"{self.path}: no frame store here (has its stage run?)")
        self._group: zarr.Group | None = zarr.open_group(self.path, mode="r")
        self._arrays: dict[str, zarr.Array] = {}  # opened on first read: opening one reads its metadata
        attrs = self._group.attrs.asdict()
        missing = [key for key in ("frame_ids", "lq_camera", "extrinsic") if key not in attrs]
        if missing:
            raise InputError(f"{self.path}: frame store attrs lack {', '.join(missing)} (a run writing it did not "
                             "finish: rerun its stage)")
        self.attrs = attrs
        self.frame_ids: list[str] = list(attrs["frame_ids"])
        self.lq_camera = Camera.from_dict(attrs["lq_camera"], f"{self.path} lq_camera")
        self.extrinsic = np.asarray(attrs["extrinsic"], dtype=np.float64)
        self.has_mask = "mask" in self._group
        self.has_lq_mask = "lq_mask" in self._group
        self.has_hq_mask = "hq_mask" in self._group
        self.lq_depth = DepthStream.from_dict(attrs["lq_depth"], f"{self.path} lq_depth") \
            if NATIVE_KEY in self._group else None  # the stream of each frame's lq_depth_native
        self.store_id: str | None = attrs.get("store_id")  # None: written before provenance was kept
        self.made_from: dict[str, Any] = dict(attrs.get("made_from", {}))
        self._identity = _identity(self.path)
        self._key = (self.path if is_url(self.path) else self.path.resolve()), self.store_id, self._identity

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_group": None, "_arrays": {}}

    def __eq__(self, other: object) -> bool:
        """The same store on disk (path, id and folder), in this process or unpickled in another."""
        return isinstance(other, FrameStore) and self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)

    @property
    def group(self) -> zarr.Group:
        """The zarr group, opened on first use in this process."""
        if self._group is None:
            self._group = zarr.open_group(self.path, mode="r")
        return self._group

    @property
    def empty_frames(self) -> list[str]:
        """Ids of the frames whose mask is empty (no object found): never trained on or split."""
        return list(self.attrs.get("empty_frames", []))

    @property
    def usable_frame_ids(self) -> list[str]:
        """The store's frame ids less its `empty_frames`, in store order."""
        empty = set(self.empty_frames)
        return [frame_id for frame_id in self.frame_ids if frame_id not in empty]

    def __len__(self) -> int:
        return len(self.frame_ids)

    def __getitem__(self, index: int) -> Frame:
        return self.read(index)

    def read(self, index: int, native: bool = True) -> Frame:
        """Frame `index`, whole; with `native` False without its native LQ depth (a larger array of
        another camera, which the training and the augmentation never read)."""
        if not -len(self) <= index < len(self):
            raise IndexError(f"{self.path}: frame index {index} out of range for {len(self)} frames")
        index %= len(self)
        arrays = {key: self._read(key, index) for key in (*RGB_KEYS, *DEPTH_KEYS)}
        mask = self._read("mask", index) if self.has_mask else None
        lq_mask = self._read("lq_mask", index) if self.has_lq_mask else None
        hq_mask = self._read("hq_mask", index) if self.has_hq_mask else None
        native = self._read(NATIVE_KEY, index) if native and self.lq_depth is not None else None
        if _identity(self.path) != self._identity:
            raise InputError(f"{self.path}: the store was replaced by another run while this one read it "
                             "(frames of two stores would mix): open it again")
        return Frame(**arrays, mask=mask, lq_mask=lq_mask, hq_mask=hq_mask, lq_depth_native=native)

    def _read(self, key: str, index: int) -> np.ndarray:
        """Frame `index` of the array `key`, whole or not at all: a missing chunk (which zarr would
        read as its fill value) or one that does not decode is an error naming the store, the
        frame and the array. Every chunk is written, empty or not (`WRITE_CONFIG`)."""
        array = self._arrays.get(key)
        if array is None:
            array = self._arrays[key] = self.group[key]
        chunk = f"{key}/{array.metadata.encode_chunk_key((index,) + (0,) * (array.ndim - 1))}"
        where = f"{self.path}: frame {self.frame_ids[index]} ({chunk})"
        if not self._chunk_exists(chunk):
            raise InputError(f"{where} is missing: the store is damaged, rerun its stage")
        try:
            return array[index]
        except (RuntimeError, ValueError, OSError) as error:
            raise InputError(f"{where} does not decode ({error}): the store is damaged, rerun its stage") from None

    def _chunk_exists(self, name: str) -> bool:
        """Whether the store holds the chunk `name` (a path below the store's root)."""
        if not is_url(self.path):
            return (self.path / name).is_file()
        store_path = self.group.store_path
        return sync(store_path.store.exists(f"{store_path.path}/{name}".lstrip("/")))

    def __iter__(self) -> Iterator[Frame]:
        return (self[index] for index in range(len(self)))

    def frame(self, frame_id: str, native: bool = True) -> Frame:
        """The frame named `frame_id` (`read`)."""
        return self.read(self.index(frame_id), native)

    def index(self, frame_id: str) -> int:
        """Position of `frame_id` in the store."""
        try:
            return self.frame_ids.index(frame_id)
        except ValueError:
            raise KeyError(f"{self.path}: no frame {frame_id!r}") from None
