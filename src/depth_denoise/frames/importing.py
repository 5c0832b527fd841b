"""The original project's captures (`rs_rgb, rs_depth, zv_rgb, zv_depth`, BGR) imported as raw pairs."""

from __future__ import annotations

import logging
from pathlib import Path

from tqdm.auto import tqdm

from depth_denoise.errors import InputError
from depth_denoise.frames.raw import RawFrames, load_original_pair

logger = logging.getLogger(__name__)


def import_original(sources: list[Path], out: Path, overwrite: bool = False) -> list[str]:
    """Convert the original project's .npz files (or folders of them) into raw pairs in `out`;
    returns the frame ids written (file stems). Colors are converted from BGR to RGB. Every file
    is checked before any is written; ids `out` already holds are refused unless `overwrite`."""
    for source in sources:
        if not source.exists():
            raise InputError(f"{source} does not exist")
    files = sorted(f for source in sources for f in (source.glob("*.npz") if source.is_dir() else [source]))
    if not files:
        raise InputError(f"no .npz files in {', '.join(map(str, sources))}")
    frames = RawFrames(out)
    taken = sorted({file.stem for file in files} & set(frames.frame_ids))
    if taken and not overwrite:
        raise InputError(f"{out} already holds frame(s) {', '.join(taken[:5])}: refusing to replace them "
                         "(--overwrite replaces them)")
    for file in tqdm(files, desc="check", unit="pair"):
        load_original_pair(file)
    for file in tqdm(files, desc="import", unit="pair"):
        frames.save(file.stem, load_original_pair(file))
    logger.info("Imported %d pairs into %s", len(files), out)
    return [file.stem for file in files]
