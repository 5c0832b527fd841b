"""The original project's captures (`rs_rgb, rs_depth, zv_rgb, zv_depth`, BGR) imported as raw pairs."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from depth_denoise.errors import InputError
from depth_denoise.files import mark_written, remove_stale_temporaries
from depth_denoise.frames.raw import RawFrames, RawPair, load_original_pair

logger = logging.getLogger(__name__)


def import_original(sources: list[Path], out: Path, overwrite: bool = False) -> list[str]:
    """Convert the original project's .npz files (or folders of them) into raw pairs in `out`;
    returns the frame ids written (file stems). Colors are converted from BGR to RGB. Every file
    is checked before any is written. A pair `out` already holds with the same contents is
    skipped (so an interrupted import resumes when run again); one with other contents is refused
    unless `overwrite`."""
    for source in sources:
        if not source.exists():
            raise InputError(f"{source} does not exist")
    files = sorted(f for source in sources for f in (source.glob("*.npz") if source.is_dir() else [source]))
    if not files:
        raise InputError(f"no .npz files in {', '.join(map(str, sources))}")
    frames = RawFrames(out)
    held = set(frames.frame_ids)
    todo, differ = [], []
    for file in tqdm(files, desc="check", unit="pair"):
        pair = load_original_pair(file)
        if file.stem in held and not overwrite:
            if not _same(frames, file.stem, pair):
                differ.append(file.stem)
            continue
        todo.append(file)
    if differ:
        raise InputError(f"{out} already holds frame(s) {', '.join(differ[:5])} with other contents: refusing to "
                         "replace them (--overwrite replaces them)")
    remove_stale_temporaries(out)
    mark_written(out, "import")
    for file in tqdm(todo, desc="import", unit="pair"):
        frames.save(file.stem, load_original_pair(file))
    logger.info("Imported %d pairs into %s (%d already there)", len(todo), out, len(files) - len(todo))
    return [file.stem for file in todo]


def _same(frames: RawFrames, frame_id: str, pair: RawPair) -> bool:
    """Whether the raw pair `frame_id` of `frames` holds exactly `pair`'s arrays."""
    try:
        held = frames.load(frame_id).arrays()
    except InputError:
        return False
    return all(np.array_equal(held[key], values, equal_nan=values.dtype.kind == "f")
               for key, values in pair.arrays().items())
