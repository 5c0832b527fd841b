"""What the project's entry points (`kedro run`, `depth-denoise`, a training process, a stage's
pool worker) set up for the process they start."""

from __future__ import annotations

import atexit
import gc
from functools import cache


@cache  # once per process
def exit_without_collecting() -> None:
    """At this process's exit, leave the objects still alive out of Python's last garbage
    collections: with torch and Lightning loaded those walk millions of objects for seconds, and
    the kernel frees the memory anyway. Exit handlers still run and files are still closed; only
    objects still in reference cycles at exit are not finalized. For an entry point only: a
    program that imports the library keeps its own exit."""
    atexit.register(gc.freeze)
