import hashlib
import math
import multiprocessing
import operator
import os
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import pytest

from depth_denoise.parallel import Parallel, ordered_map, resolve_workers
from tests.helpers import TINY, run


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_back_in_input_order(workers):
    # a function of the standard library: a spawned worker imports its module, and this file's
    # imports (torch, Kedro) would cost each worker seconds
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


@pytest.mark.slow
def test_a_dask_local_cluster_writes_the_same_bytes_as_one_process(project):
    here = {"simulate": {**TINY, "num_frames": 4, "resolution_scale": 0.25},
            "dataset": {"workers": 1, "cluster": None, "split": {"fractions": [0.5, 0.25, 0.25]}}}
    on_dask = {"simulate": {**here["simulate"], "workers": 2, "cluster": "local"},
               "dataset": {**here["dataset"], "workers": 2, "cluster": "local"}}
    data = project / "data"
    stores = [data / "01_raw" / "frames"] + [data / layer / "frames.zarr" for layer in ("02_aligned", "03_masked",
                                                                                        "04_augmented")]
    run(project, "simulate", here)
    run(project, "dataset", here)
    digests = [store_digest(store) for store in stores]
    run(project, "simulate", on_dask)
    run(project, "dataset", on_dask)  # two worker processes, each writing its frames into the stores
    assert [store_digest(store) for store in stores] == digests


def test_cluster_parameter_is_checked():
    assert Parallel.from_params(2, None) == Parallel(2)
    with pytest.raises(ValueError, match="dataset.cluster must be null, local or a scheduler address"):
        Parallel.from_params(2, "my-laptop")
