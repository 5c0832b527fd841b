"""The scale-out paths against the real services they promise: frame stores in an S3 object store
written by Dask workers in other processes, and one Optuna study in PostgreSQL shared by runs
started at once."""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import yaml

from depth_denoise.errors import InputError
from depth_denoise.frames import FrameStore
from tests.helpers import SMALL_DATASET, run, run_beside
from tests.services.conftest import free_port, wait_for_port

STORES = {"aligned_frames": "02_aligned", "masked_frames": "03_masked", "augmented_frames": "04_augmented"}
KEDRO = Path(sys.executable).parent / "kedro"


def digest(files: dict[str, bytes]) -> str:
    """sha256 over a store's files by relative name."""
    total = hashlib.sha256()
    for name in sorted(files):
        total.update(name.encode())
        total.update(files[name])
    return total.hexdigest()


def local_digest(store: Path) -> str:
    return digest({p.relative_to(store).as_posix(): p.read_bytes() for p in store.rglob("*") if p.is_file()})


def s3_digest(url: str) -> str:
    import s3fs

    filesystem = s3fs.S3FileSystem(skip_instance_cache=True)
    root = url.removeprefix("s3://")
    return digest({path[len(root) + 1:]: filesystem.cat_file(path) for path in filesystem.find(root)})


def on_s3(project: Path, bucket: str) -> dict[str, str]:
    """Point the project's frame stores at `bucket` (conf/local/catalog.yml); their URLs by name."""
    import s3fs

    s3fs.S3FileSystem(skip_instance_cache=True).makedirs(bucket, exist_ok=True)
    urls = {name: f"s3://{bucket}/{layer}.zarr" for name, layer in STORES.items()}
    write_catalog(project, urls)
    return urls


def write_catalog(project: Path, urls: dict[str, str]) -> None:
    catalog = {name: {"type": "depth_denoise.datasets.FrameStoreDataset", "filepath": url}
               for name, url in urls.items()}
    (project / "conf" / "local" / "catalog.yml").write_text(yaml.safe_dump(catalog))


def dask_cluster(workers: int) -> tuple[str, list[subprocess.Popen]]:
    """A Dask scheduler and `workers` single-threaded workers, each its own process over TCP on
    localhost (as on several machines), without a nanny process each (one interpreter less to
    start per worker); they inherit this environment's S3 credentials."""
    port = free_port()
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", str(port), "--no-dashboard"], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
    if not wait_for_port(port, scheduler, 60):
        scheduler.kill()
        pytest.skip("a Dask scheduler did not start on localhost")
    address = f"tcp://127.0.0.1:{port}"
    started = [scheduler] + [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                                               "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                             for _ in range(workers)]
    from distributed import Client

    with Client(address, timeout=60) as client:
        client.wait_for_workers(workers, timeout=120)
    return address, started


@pytest.mark.slow(seconds=20)
def test_frame_stores_in_s3_written_by_dask_workers_read_back_byte_identical(small_dataset_project, s3):
    project = small_dataset_project  # 6 frames and the stores one process wrote of them (SMALL_DATASET)
    local = {name: local_digest(project / "data" / layer / "frames.zarr") for name, layer in STORES.items()}

    # Dask's local cluster writes the same bytes as one process: tests/test_parallel.py
    urls = on_s3(project, "tcp-cluster")
    address, processes = dask_cluster(2)
    try:
        run(project, "dataset", {"dataset": {**SMALL_DATASET["dataset"], "workers": 2, "cluster": address}})
    finally:
        for process in processes:
            process.terminate()
            process.wait(timeout=60)
    assert {name: s3_digest(url) for name, url in urls.items()} == local


@pytest.mark.slow(seconds=20)
def test_a_run_killed_midway_leaves_an_s3_store_the_next_stage_refuses_and_a_rerun_completes(small_project, s3):
    import s3fs

    project = small_project
    (project / "conf" / "local" / "parameters.yml").write_text(yaml.safe_dump(SMALL_DATASET))
    urls = on_s3(project, "killed")
    aligned = urls["aligned_frames"].removeprefix("s3://")
    filesystem = s3fs.S3FileSystem(skip_instance_cache=True)
    process = subprocess.Popen([str(KEDRO), "run", "--pipeline", "dataset"], cwd=project, start_new_session=True,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and process.poll() is None:  # kill it once the first frame is in
        filesystem.invalidate_cache()
        if filesystem.exists(f"{aligned}/lq_depth/c/0/0/0"):
            os.killpg(process.pid, signal.SIGKILL)
            break
        time.sleep(0.05)
    process.wait(timeout=60)
    assert process.returncode == -signal.SIGKILL, "the run ended before its first frame was written"
    with pytest.raises(ValueError, match="did not finish: rerun its stage"):
        FrameStore(urls["aligned_frames"])
    with pytest.raises(Exception, match=r"attrs lack frame_ids.*did not finish"):
        run(project, "dataset", nodes=["mask"])
    run(project, "dataset")
    store = FrameStore(urls["augmented_frames"])
    masked, aligned = FrameStore(urls["masked_frames"]), FrameStore(urls["aligned_frames"])
    assert len(store) > 0 and masked.frame_ids == aligned.frame_ids


@pytest.mark.parametrize("case", ["no bucket", "wrong credentials", "no server"])
def test_an_unreachable_bucket_is_one_line_naming_the_url_and_nothing_local_is_touched(tiny_project, s3, case,
                                                                                      monkeypatch, caplog):
    """In this process (`kedro run` prints such an error as one line: tests/test_user_data.py)."""
    urls = on_s3(tiny_project, "reachable")
    if case == "no bucket":
        write_catalog(tiny_project, {name: url.replace("reachable", "absent") for name, url in urls.items()})
    elif case == "wrong credentials":
        monkeypatch.setenv("AWS_SECRET_ACCESS_KEY", "not-the-secret")
        monkeypatch.setenv("AWS_ACCESS_KEY_ID", "AKIANOTAUSER")
    else:
        monkeypatch.setenv("AWS_ENDPOINT_URL", f"http://127.0.0.1:{free_port()}")
    before = sorted(p.relative_to(tiny_project) for p in (tiny_project / "data").rglob("*"))
    with pytest.raises(InputError) as raised:
        run(tiny_project, "dataset")
    message = str(raised.value)
    assert message.startswith("catalog aligned_frames: cannot reach s3://") and "\n" not in message
    assert "not-the-secret" not in message + caplog.text
    assert sorted(p.relative_to(tiny_project) for p in (tiny_project / "data").rglob("*")) == before


@pytest.mark.slow(seconds=15)
def test_runs_started_at_once_add_distinct_trials_to_one_study_in_postgresql(small_dataset_project, postgres):
    project = small_dataset_project
    params = {
        **SMALL_DATASET,
        "train": {"loader_workers": 0, "batch_size": 2},
        "hpo": {"trials": 1, "max_epochs": 1, "space": {"channels": [4], "image_scale": [0.25]},
                "storage": postgres, "study_name": "shared"},
    }
    copies = [project, project.parent / "machine_b"]
    shutil.copytree(project, copies[1])
    for copy in copies:
        (copy / "conf" / "local" / "parameters.yml").write_text(yaml.safe_dump(params))
    # a kedro run and this process's at once (a later run resumes the study on the same code path as
    # on the default storage: tests/pipelines/test_train_pipeline.py)
    run_beside(*copies, "hpo")
    trials = optuna.load_study(study_name="shared", storage=postgres).trials
    assert sorted(t.number for t in trials) == [0, 1]
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert len({t.params["learning_rate"] for t in trials}) == 2  # each run drew its own point
    assert not (project / "data" / "06_models" / "hpo.db").exists()  # nothing went to the local default


def test_an_unreachable_database_is_one_line_naming_it_without_its_password(tiny_project):
    storage = f"postgresql+psycopg://ci:hunter2@127.0.0.1:{free_port()}/hpo"
    with pytest.raises(ValueError, match=r"parameter hpo.storage: cannot open the study's database "
                                         r"postgresql\+psycopg://ci:\*\*\*@127\.0\.0\.1:\d+/hpo \(") as error:
        from depth_denoise.model.hpo import open_storage

        open_storage(storage, tiny_project / "data" / "06_models")
    assert "hunter2" not in str(error.value) and "\n" not in str(error.value)
