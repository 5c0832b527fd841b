"""Writing files and folders so that a reader never sees them half-written."""

from __future__ import annotations

import io
import os
import re
import shutil
import tempfile
import zipfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
from tqdm.auto import tqdm

from depth_denoise.errors import InputError


@contextmanager
def atomic_file(path: Path) -> Iterator[BinaryIO]:
    """A binary file to write `path` through: a hidden temporary in the same folder, renamed over
    `path` when the block ends, removed if it raises."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.fchmod(handle, 0o666 & ~_umask())  # mkstemp makes 0600: the file gets the mode open() would give
    try:
        with os.fdopen(handle, "wb") as file:
            yield file
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


#: the name `atomic_file` gives its temporary: `.<stem>.<8 characters of mkstemp>.<suffix>`
TEMPORARY = re.compile(r"^\..+\.[a-z0-9_]{8}\.[A-Za-z0-9]+$")


def remove_stale_temporaries(folder: Path) -> None:
    """Remove what `atomic_file` left in `folder` when its process was killed (call it only
    while no other process writes there: under `data/.lock`)."""
    folder = Path(folder)
    if folder.is_dir():
        for path in folder.iterdir():
            if path.is_file() and TEMPORARY.match(path.name):
                path.unlink(missing_ok=True)


def _umask() -> int:
    """The process's umask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: deflate level 6 (np.savez_compressed's): a full-size raw pair in 7.9 MB of 30.6 and about 1 s
#: (level 1: 9.2 MB, 0.4 s); np.load reads it as it reads np.savez's files
NPZ_LEVEL = 6
NPZ_TIME = (1980, 1, 1, 0, 0, 0)  # every member's timestamp: the same arrays give the same bytes


def save_npz_atomic(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write arrays to `path` (.npz, compressed) atomically (`atomic_file`)."""
    with atomic_file(path) as file, zipfile.ZipFile(file, "w", zipfile.ZIP_DEFLATED, compresslevel=NPZ_LEVEL) as npz:
        for key, values in arrays.items():
            array = io.BytesIO()
            np.lib.format.write_array(array, np.asanyarray(values), allow_pickle=False)
            npz.writestr(zipfile.ZipInfo(f"{key}.npy", date_time=NPZ_TIME), array.getbuffer(),
                         compress_type=zipfile.ZIP_DEFLATED, compresslevel=NPZ_LEVEL)


def npz_names(folder: Path) -> list[str]:
    """Sorted stems of the folder's `<name>.npz` files (hidden temporaries skipped; none when
    the folder is absent)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    return sorted(path.stem for path in folder.glob("*.npz") if not path.name.startswith("."))


def partial_folder(path: Path) -> Path:
    """A hidden sibling (removed if left over)  of `path` to build its replacement in."""
    partial = path.with_name(f".{path.name}.partial")
    shutil.rmtree(partial, ignore_errors=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    return partial


def replace_folder(partial: Path, path: Path) -> None:
    """Swap the finished folder `partial` in at `path`, removing what was there."""
    previous = path.with_name(f".{path.name}.previous")
    shutil.rmtree(previous, ignore_errors=True)
    if path.exists():
        path.rename(previous)
    partial.rename(path)
    shutil.rmtree(previous, ignore_errors=True)


WRITER_MARKER = ".written_by"  # the commands that wrote files of a folder, one a line


def read_names(path: Path) -> set[str]:
    """The names listed in the file `path`, one a line (none when it is absent)."""
    path = Path(path)
    return set(path.read_text().split()) if path.is_file() else set()


def write_names(path: Path, names: set[str]) -> None:
    """List `names` in the file `path`, one a line, sorted, atomically (`atomic_file`)."""
    with atomic_file(path) as file:
        file.write("".join(f"{name}\n" for name in sorted(names)).encode())


def writers(folder: Path) -> set[str]:
    """The commands that wrote files of `folder` (its `WRITER_MARKER`)."""
    return read_names(Path(folder) / WRITER_MARKER)


def mark_written(folder: Path, writer: str) -> None:
    """Record in `folder` (made if absent) that `writer` (e.g. "import") writes files into it."""
    names = writers(folder)
    if writer not in names:
        write_names(Path(folder) / WRITER_MARKER, names | {writer})


@dataclass
class NpzStream:
    """Arrays to be written as `<name>.npz`, one dict per name, produced lazily. With `writer`
    (e.g. "simulate"), a folder holding files another writer made (captures, imports) is
    replaced only with `overwrite`."""

    names: list[str]
    items: Iterable[dict[str, np.ndarray]]
    writer: str | None = None
    overwrite: bool = False


def write_npz_folder(folder: Path, stream: NpzStream) -> None:
    """Write the stream as the folder's whole content: into a hidden sibling folder first,
    swapped in only once every file is written."""
    folder = Path(folder)
    existing = npz_names(folder)
    written_by = writers(folder)
    others = sorted(written_by - {stream.writer}) or ["an unknown writer"]
    if stream.writer and existing and written_by != {stream.writer} and not stream.overwrite:
        raise InputError(f"{folder} holds files that {stream.writer} did not write ({', '.join(others)} wrote "
                         f"some of its {len(existing)}): refusing to replace them; move them away, or set "
                         f"{stream.writer}.overwrite: true to replace them")
    partial = partial_folder(folder)
    partial.mkdir()
    if stream.writer:
        (partial / WRITER_MARKER).write_text(stream.writer + "\n")
    items = tqdm(stream.items, total=len(stream.names), desc=folder.name, unit="file")
    for name, arrays in zip(stream.names, items, strict=True):
        save_npz_atomic(partial / f"{name}.npz", arrays)
    replace_folder(partial, folder)
