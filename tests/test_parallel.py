import hashlib
import math
import multiprocessing
import operator
import os
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import pytest

from depth_denoise.parallel import Parallel, local_cluster, ordered_map, resolve_workers
from tests.helpers import SIMULATIONS, SMALL_DATASET, run
from tests.workers import exits_without_collecting, stages_imported


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_back_in_input_order(workers):
    # a function of the standard library: a worker imports its module, and this file's imports
    # (torch, Kedro) would cost each worker seconds
    assert list(ordered_map(math.factorial, range(20), workers)) == [math.factorial(v) for v in range(20)]


def test_stages_share_their_workers_and_a_dead_worker_is_replaced():
    """Functions of the standard library, as above: `operator.call(os.getpid)` is the worker's pid."""
    first = set(ordered_map(operator.call, [os.getpid] * 8, 2))
    started = {child.pid for child in multiprocessing.active_children()}
    assert os.getpid() not in first and first <= started
    assert set(ordered_map(operator.call, [os.getpid] * 8, 2)) <= started  # the next stage starts none
    with pytest.raises(BrokenProcessPool):
        list(ordered_map(os._exit, [1, 1], 2))
    again = set(ordered_map(operator.call, [os.getpid] * 8, 2))
    assert again and not again & started


def test_a_stage_s_workers_exit_without_the_last_garbage_collections():
    """As the commands do: each worker called `entry.exit_without_collecting` as it started."""
    assert set(ordered_map(operator.call, [exits_without_collecting] * 8, 2)) == {True}


def test_a_stage_s_new_workers_start_with_the_stages_imported():
    """Forked from the pool's server, which imported `parallel.STAGE_MODULES` once: a new worker's
    first calls find them imported, though they import only tests/workers.py themselves."""
    with pytest.raises(BrokenProcessPool):  # the workers so far end: the next ones are new
        list(ordered_map(os._exit, [1, 1], 2))
    assert set(ordered_map(operator.call, [stages_imported] * 2, 2)) == {True}


def test_workers_are_checked():
    assert resolve_workers(3) == 3
    assert resolve_workers(None) >= 1
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="dataset.workers"):
            resolve_workers(bad)


def store_digest(path) -> str:
    """sha256 over every file of a frame store (names and bytes)."""
    digest = hashlib.sha256()
    for file in sorted(p for p in Path(path).rglob("*") if p.is_file()):
        digest.update(str(file.relative_to(path)).encode())
        digest.update(file.read_bytes())
    return digest.hexdigest()


@pytest.mark.slow(seconds=15)
def test_a_dask_local_cluster_writes_the_same_bytes_as_one_process(small_dataset_project):
    """The session's small simulation and its dataset (one process each: tests/conftest.py), made
    again in the same project by two worker processes of a LocalCluster, each writing its frames
    into the stores."""
    data = small_dataset_project / "data"
    stores = [data / "01_raw" / "frames"] + [data / layer / "frames.zarr" for layer in ("02_aligned", "03_masked",
                                                                                        "04_augmented")]
    digests = [store_digest(store) for store in stores]
    on_dask = {"workers": 2, "cluster": "local"}
    try:
        run(small_dataset_project, "simulate", {"simulate": {**SIMULATIONS["small"], **on_dask}})
        run(small_dataset_project, "dataset", {"dataset": {**SMALL_DATASET["dataset"], **on_dask}})
    finally:  # kept for the process's later stages (`local_cluster`): idle, its scheduler and two
        if local_cluster.cache_info().currsize:  # workers would take ~0.13 CPU-s a second from the next tests
            local_cluster(on_dask["workers"]).close()
            local_cluster.cache_clear()
    assert [store_digest(store) for store in stores] == digests


def test_cluster_parameter_is_checked():
    assert Parallel.from_params(2, None) == Parallel(2)
    with pytest.raises(ValueError, match="dataset.cluster must be null, local or a scheduler address"):
        Parallel.from_params(2, "my-laptop")
