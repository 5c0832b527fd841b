"""Per-frame work in worker processes, results in order, memory bounded."""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from typing import TypeVar

from depth_denoise.errors import InputError

PR_SET_PDEATHSIG = 1  # prctl option (linux/prctl.h)
In = TypeVar("In")
Out = TypeVar("Out")


def resolve_workers(workers: int | None, parameter: str = "dataset.workers") -> int:
    """`workers` itself, or every core when None; raises naming `parameter` on anything else."""
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"parameter {parameter} must be a positive integer or null (all cores), got {workers!r}")
    return workers


def die_with_parent() -> None:
    """Ask the kernel to end this (worker) process when its parent dies, even by SIGKILL (Linux's
    PR_SET_PDEATHSIG; elsewhere nothing), so a killed run leaves no workers behind."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def ordered_map(function: Callable[[In], Out], items: Iterable[In], workers: int) -> Iterator[Out]:
    """`map(function, items)` over `workers` processes, yielding in input order with at most
    2 x workers results in flight, so memory stays bounded however many items there are.
    `function` must be importable (module level); with one worker it runs in this process."""
    if workers == 1:
        yield from map(function, items)
        return
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=die_with_parent) as pool:
        pending: deque[Future[Out]] = deque()
        for item in items:
            pending.append(pool.submit(function, item))
            if len(pending) >= 2 * workers:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
