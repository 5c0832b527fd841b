"""One writer at a time for a data folder, and the leftovers of killed writers cleaned.

`DataLock(folder)` takes an exclusive `flock` on `folder/.lock` and writes the holder's pid and
command into it; a second writer stops at once with an error naming them. The kernel drops the
lock when its process dies, so a killed run never leaves the folder locked.
"""

from __future__ import annotations

import fcntl
import logging
import os
import shutil
from pathlib import Path

from depth_denoise.errors import InputError

logger = logging.getLogger(__name__)


class DataLock:
    """An exclusive lock on a data folder, held from `acquire` to `release` (or the process's end)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self._fd: int | None = None

    def acquire(self, command: str) -> None:
        """Take the lock for `command`, or raise naming the process that holds it."""
        self.folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.folder / ".lock", os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 4096, 0).decode(errors="replace").strip() or "another process"
            os.close(fd)
            raise InputError(f"{self.folder} is being written by {holder}: wait for it to finish, or stop "
                             "it, then run again") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} ({command})".encode(), 0)
        self._fd = fd

    def release(self) -> None:
        """Give the lock up (nothing when not held)."""
        if self._fd is not None:
            os.ftruncate(self._fd, 0)
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> DataLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def remove_stale_partials(folder: Path) -> list[Path]:
    """Remove the hidden `.<name>.partial` / `.<name>.previous` folders that killed writers left
    below `folder` (call it holding the folder's `DataLock`: then no live writer owns them)."""
    stale = [path for pattern in (".*.partial", ".*.previous") for path in Path(folder).rglob(pattern)
             if path.is_dir()]
    for path in stale:
        shutil.rmtree(path, ignore_errors=True)
        logger.info("Removed %s, left by a run that did not finish", path)
    return stale
