"""Per-frame work in worker processes or on a Dask cluster, results in order, memory bounded."""

from __future__ import annotations

import atexit
import contextlib
import multiprocessing
import os
import threading
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from functools import cache, partial
from typing import Any, TypeVar

from depth_denoise.entry import exit_without_collecting
from depth_denoise.errors import InputError
from depth_denoise.params import check_number

#: the modules of the per-frame work (the functions given to `Parallel.map`), which the fork
#: server of a process's pools imports once: each worker is a fork of it, with them imported
#: and their memory shared, not a new interpreter importing them again (2.7 s here for each)
STAGE_MODULES = ("depth_denoise.frames.align", "depth_denoise.masking.stage", "depth_denoise.augmentation.augment",
                 "depth_denoise.rig.simulated")
In = TypeVar("In")
Out = TypeVar("Out")


def resolve_workers(workers: int | None, parameter: str = "dataset.workers") -> int:
    """`workers` itself, or every core when None; raises naming `parameter` on anything else."""
    check_number(workers, parameter, integer=True, minimum=1, nullable=True)
    return (os.cpu_count() or 1) if workers is None else workers


def die_with_parent() -> None:
    """End this (worker) process as soon as the process whose pool it belongs to ends, even by
    SIGKILL: a thread of its own waits on multiprocessing's sentinel of that process, a pipe the
    kernel closes when it ends (so also when it ended while this worker was starting). Then
    the pool's fork server, which waits for that process and its workers, ends too: a killed run
    leaves no process behind."""
    owner = multiprocessing.parent_process()
    if owner is not None:
        threading.Thread(target=_exit_after, args=(owner,), name="die_with_parent", daemon=True).start()


def _exit_after(owner: multiprocessing.process.BaseProcess) -> None:
    """End this process once `owner` (the pool's process) has ended."""
    owner.join()
    os._exit(1)


def start_worker() -> None:
    """A stage's pool worker as it starts: it ends with the process whose pool it belongs to
    (`die_with_parent`) and exits without Python's last garbage collections, as the commands do
    (`entry.exit_without_collecting`: a pool's shutdown then takes about a sixth of the time)."""
    die_with_parent()
    exit_without_collecting()


def ordered_map(function: Callable[[In], Out], items: Iterable[In], workers: int) -> Iterator[Out]:
    """`map(function, items)` over `workers` processes, yielding in input order with at most
    2 x workers results in flight, so memory stays bounded however many items there are.
    `function` must be importable (module level); with one worker it runs in this process. The
    workers are started by the first stage that needs them and kept for the stages after it
    (they end with this process: `_POOLS`), forked from a server that has imported
    `STAGE_MODULES` (`worker_context`). Stopped early (an error), calls not yet started are
    dropped and running ones finish first."""
    if workers == 1:
        yield from map(function, items)
        return
    pools = vars(_POOLS)
    key = (os.getpid(), workers)
    if key not in pools:
        pools[key] = ProcessPoolExecutor(max_workers=workers, mp_context=worker_context(),
                                         initializer=start_worker)
    try:
        yield from _in_order(pools[key].submit, function, items, 2 * workers, settle=wait)
    except BrokenProcessPool:  # a worker died (killed, out of memory): the next stage starts new ones
        del pools[key]
        raise


#: this thread's worker pools, by process (a forked child starts its own) and worker count
_POOLS = threading.local()


def worker_context() -> multiprocessing.context.BaseContext:
    """The start method of the pools' workers: multiprocessing's fork server, started by this
    process's first pool with its main module (as multiprocessing does) and `STAGE_MODULES`
    imported (the workers keep the environment it started with, as a Dask `local_cluster`'s
    do); spawn where there is none (Windows)."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["__main__", *STAGE_MODULES])
    return context


def _in_order(submit: Callable[..., Any], function: Callable[[In], Out], items: Iterable[In], limit: int,
              settle: Callable[[Iterable[Any]], Any] = lambda futures: None) -> Iterator[Out]:
    """The results of `submit(function, item)` futures in input order, at most `limit` in flight.
    Stopped early, the futures left are cancelled and given to `settle` (to wait for the running)."""
    pending: deque[Any] = deque()
    try:
        for item in items:
            pending.append(submit(function, item))
            if len(pending) >= limit:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
    finally:
        for future in pending:
            future.cancel()
        settle(pending)


def check_cluster(cluster: str | None, parameter: str = "dataset.cluster") -> str | None:
    """`cluster` itself when it is None, "local" or a scheduler address ("tcp://host:8786");
    raises naming `parameter` otherwise, or when Dask's distributed package is missing."""
    if cluster is None:
        return None
    if not isinstance(cluster, str) or not (cluster == "local" or "://" in cluster):
        raise InputError(f"parameter {parameter} must be null, local or a scheduler address (tcp://host:8786), "
                         f"got {cluster!r}")
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise InputError(f"parameter {parameter} = {cluster!r} needs Dask: pip install -e '.[cluster]'") from None
    return cluster


@contextlib.contextmanager
def dask_client(cluster: str, workers: int) -> Iterator[Any]:
    """A Dask client of `cluster`: this process's LocalCluster of `workers` single-threaded
    processes for "local" (`local_cluster`), else the scheduler at that address."""
    import distributed

    with distributed.Client(local_cluster(workers) if cluster == "local" else cluster) as client:
        yield client


@cache
def local_cluster(workers: int) -> Any:
    """A LocalCluster of `workers` single-threaded processes, started once per process and shared
    by every stage that runs on it (its workers start in seconds: each imports the project),
    closed when the process ends."""
    import distributed

    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    atexit.register(cluster.close)
    return cluster


def cluster_map(function: Callable[[In], Out], items: Iterable[In], cluster: str, workers: int) -> Iterator[Out]:
    """`map(function, items)` on the Dask `cluster`, yielding in input order with at most
    2 x (its worker count) tasks in flight; `function` and the items must pickle."""
    with dask_client(cluster, workers) as client:
        limit = 2 * max(1, len(client.scheduler_info()["workers"]))
        yield from _in_order(partial(client.submit, pure=False), function, items, limit)


@dataclass(frozen=True)
class Parallel:
    """Where per-frame work runs: `workers` local processes, or the Dask `cluster` ("local": a
    LocalCluster of `workers` processes; or a scheduler address)."""

    workers: int
    cluster: str | None = None

    @classmethod
    def from_params(cls, workers: int | None, cluster: str | None, section: str = "dataset") -> Parallel:
        """From `<section>.workers` and `<section>.cluster`; raises naming a bad one."""
        return cls(resolve_workers(workers, f"{section}.workers"), check_cluster(cluster, f"{section}.cluster"))

    def map(self, function: Callable[[In], Out], items: Iterable[In]) -> Iterator[Out]:
        """`map(function, items)` in input order, here or on the cluster."""
        if self.cluster is None:
            return ordered_map(function, items, self.workers)
        return cluster_map(function, items, self.cluster, self.workers)
