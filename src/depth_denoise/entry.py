"""What the project's entry points (`kedro run`, `depth-denoise`, a training process, a stage's
pool worker) set up for the process they start."""

from __future__ import annotations

import atexit
import gc
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache


@cache  # once per process
def exit_without_collecting() -> None:
    """At this process's exit, leave the objects still alive out of Python's last garbage
    collections: with torch and Lightning loaded those walk millions of objects for seconds, and
    the kernel frees the memory anyway. Exit handlers still run and files are still closed; only
    objects still in reference cycles at exit are not finalized. For an entry point only: a
    program that imports the library keeps its own exit."""
    atexit.register(gc.freeze)


@contextmanager
def importing_without_collecting() -> Iterator[None]:
    """Python's garbage collector off while an entry point imports what it runs, then the objects
    those imports made (modules, classes, functions) frozen out of the process's later
    collections: a training process's imports of torch and Lightning set off seven full
    collections (0.85 s here), and each later one walked their 440 k objects again."""
    gc.disable()
    try:
        yield
    finally:
        freeze_imports()


def freeze_imports() -> None:
    """The objects this process has made so far (its imports', the collector having been off)
    frozen out of its later garbage collections, and the collector on again."""
    gc.freeze()
    gc.enable()
