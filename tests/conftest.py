"""Shared fixtures: the project's own configuration, small cameras, temporary project copies, and
one tiny simulation per session that the tests reading raw frames copy."""

from __future__ import annotations

import gc
import os

gc.disable()  # until this process's imports are done (`_imported`)
os.environ["KEDRO_DISABLE_TELEMETRY"] = "true"
WORKER = "PYTEST_XDIST_WORKER" in os.environ  # a test worker of `pytest -n`, not its controller
if WORKER:  # one thread per test worker (and its children): the workers share the cores
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(variable, "1")

import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from depth_denoise.entry import exit_without_collecting, freeze_imports  # noqa: E402
from tests.helpers import (  # noqa: E402
    PROJECT,
    SIMULATIONS,
    SMALL_DATASET,
    TRACKING_OFF,
    made_once,
    parameters,
    run,
    tracked,
    with_small_imagers,
)


@pytest.fixture
def rig_params() -> dict:
    """conf/base rig parameters (full-size D435 and Zivid One+, the original extrinsic)."""
    return parameters("rig")


@pytest.fixture
def simulate_params() -> dict:
    """conf/base simulate parameters, scaled down to tiny images for speed, the D435's IR pair
    too (the sensor's own tests, tests/rig/test_active_stereo.py, use conf/base's)."""
    params = {**parameters("simulate"), "num_frames": 3, "num_unseen_frames": 0, "resolution_scale": 0.1, "workers": 1}
    return with_small_imagers(params)


@pytest.fixture
def board_params() -> dict:
    """conf/base ChArUco board geometry."""
    return parameters("dataset")["calibration"]["board"]


@pytest.fixture
def extrinsic(rig_params: dict) -> np.ndarray:
    return np.array(rig_params["extrinsic"], dtype=float)


#: the environment variable naming the file `tests.kernels` writes once Numba's kernels are compiled
KERNELS = "DEPTH_DENOISE_TEST_KERNELS"
_compiling: list[subprocess.Popen] = []  # the controller's kernel process


def pytest_configure(config: pytest.Config) -> None:
    """This process (the controller or a test worker) exits as the project's commands do, without
    Python's last garbage collections walking what the tests left: seconds with torch loaded,
    at the end of the run. The controller of `pytest -n` starts a process compiling Numba's
    kernels (`tests.kernels`) while its workers import the tests, and imports nothing more (its
    workers start as soon as it is set up)."""
    exit_without_collecting()
    if WORKER or not config.getoption("numprocesses", None):
        return
    marker = Path(tempfile.mkdtemp(prefix="depth_denoise_kernels_")) / "compiled"
    os.environ[KERNELS] = str(marker)  # the workers it starts next inherit it
    _compiling.append(subprocess.Popen([sys.executable, "-m", "tests.kernels", str(marker)], cwd=PROJECT))
    _imported()


def pytest_collection_finish(session: pytest.Session) -> None:
    """A process that runs tests has imported them all now. Before any test copies the project,
    Numba's kernels are in src/'s cache (`tests.kernels`): compiled once, by the controller's
    process beside the test workers of `pytest -n` as they import the tests, not by each worker;
    here where this process runs every test, or where that process failed."""
    from tests.kernels import compile_kernels  # here: the controller of `pytest -n` does not import it

    marker = Path(os.environ[KERNELS]) if WORKER and KERNELS in os.environ else None
    deadline = time.monotonic() + 300
    while marker is not None and not marker.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    if marker is None or not marker.exists() or marker.read_text() != "ok":
        compile_kernels()
    _imported()


def pytest_unconfigure(config: pytest.Config) -> None:
    """The controller's kernel process has ended (long before); its marker's folder goes."""
    if _compiling:
        _compiling[0].wait()
        shutil.rmtree(Path(os.environ[KERNELS]).parent, ignore_errors=True)


def _imported() -> None:
    """The objects this process's imports made (over a million in a test worker: torch, Lightning,
    Kedro, MLflow, the test modules) stay out of the run's garbage collections
    (`entry.freeze_imports`), and the full collections come a tenth as often: before, each walked
    them all, about 0.3 s, twenty times a worker (twelve of them while it imported, with the
    collector now off until this call)."""
    gc.set_threshold(700, 10, 100)
    freeze_imports()


#: pytest's cache key of each test's duration in the last run that ran it (setup, call and
#: teardown, s): the order of the next run
DURATIONS = "depth_denoise/durations"
_durations: dict[str, float] = {}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The slow tests first, the longest first: by the durations an earlier run here left, else
    (a fresh clone) by their markers' `seconds`. The workers of `pytest -n` then share the short
    ones at the end instead of one worker finishing a long test alone."""
    last = config.cache.get(DURATIONS, {}) if getattr(config, "cache", None) else {}
    items.sort(key=lambda item: _order(item, last))


def _order(item: pytest.Item, last: dict[str, float]) -> tuple[bool, float]:
    """The sort key of `item`: not slow, then minus its duration (`last`'s, else its marker's `seconds`)."""
    marker = item.get_closest_marker("slow")
    expected = marker.kwargs.get("seconds", 0.0) if marker else 0.0
    return marker is None, -last.get(item.nodeid, expected)


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """The controller (which sees every worker's reports) adds up each test's phases."""
    if not WORKER:
        _durations[report.nodeid] = _durations.get(report.nodeid, 0.0) + report.duration


def pytest_sessionfinish(session: pytest.Session) -> None:
    """The controller keeps this run's durations for the next run's order."""
    cache = getattr(session.config, "cache", None)
    if cache is not None and _durations:
        cache.set(DURATIONS, {**cache.get(DURATIONS, {}), **_durations})


def copy_project(root: Path) -> Path:
    """`root`: a copy of the project (pyproject.toml, conf/, src/) with empty data folders, its
    runs not tracked (`TRACKING_OFF`; `helpers.tracked` turns it on)."""
    root.mkdir()
    shutil.copy(PROJECT / "pyproject.toml", root)
    shutil.copy(PROJECT / ".telemetry", root)
    # with the bytecode and numba caches (their files keep their times, so they stay valid): a
    # process started in the copy does not compile the package and its kernels again
    shutil.copytree(PROJECT / "src", root / "src", ignore=shutil.ignore_patterns("*.egg-info"))
    shutil.copytree(PROJECT / "conf", root / "conf", ignore=shutil.ignore_patterns("local"))
    (root / "conf" / "local").mkdir()
    (root / TRACKING_OFF).write_text("tracking: {enabled: false}\n")
    for layer in ("01_raw", "02_aligned", "03_masked", "04_augmented", "05_model_input", "06_models",
                  "07_model_output", "08_reporting", "09_tracking"):
        (root / "data" / layer).mkdir(parents=True)
    return root


@pytest.fixture
def project(tmp_path: Path) -> Path:
    """A copy of the project with empty data folders."""
    return copy_project(tmp_path / "project")


def _simulated(tmp_path_factory: pytest.TempPathFactory, name: str) -> Path:
    """data/01_raw of one `kedro run --pipeline=simulate` with SIMULATIONS[name], made once per
    run for every test worker: tests copy it and never write into it."""
    with made_once(tmp_path_factory, f"simulated_{name}") as (folder, make):
        if make:
            folder.mkdir()
            run(copy_project(folder / "project"), "simulate", {"simulate": SIMULATIONS[name]})
    return folder / "project" / "data" / "01_raw"


def _with_raw(project: Path, raw: Path) -> Path:
    shutil.rmtree(project / "data" / "01_raw")
    shutil.copytree(raw, project / "data" / "01_raw")
    return project


@pytest.fixture(scope="session")
def tiny_raw(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _simulated(tmp_path_factory, "tiny")


@pytest.fixture(scope="session")
def small_raw(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _simulated(tmp_path_factory, "small")


@pytest.fixture
def tiny_project(project: Path, tiny_raw: Path) -> Path:
    """A project copy whose data/01_raw holds the TINY simulation (3 frames at 0.1 scale)."""
    return _with_raw(project, tiny_raw)


@pytest.fixture
def small_project(project: Path, small_raw: Path) -> Path:
    """A project copy whose data/01_raw holds the small simulation (6 frames at 0.25 scale)."""
    return _with_raw(project, small_raw)


@pytest.fixture(scope="session")
def small_data(tmp_path_factory: pytest.TempPathFactory, small_raw: Path) -> Path:
    """data/ of the small simulation after one `kedro run --pipeline=dataset` with SMALL_DATASET
    and tracking on (the pipeline is not tracked: tests/test_tracking.py checks), made once per
    run for every test worker: tests copy it and never write into it."""
    with made_once(tmp_path_factory, "small_dataset") as (folder, make):
        if make:
            folder.mkdir()
            run(tracked(_with_raw(copy_project(folder / "project"), small_raw)), "dataset", SMALL_DATASET)
    return folder / "project" / "data"


@pytest.fixture(scope="session")
def empty_store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An MLflow store (SQLite) with its tables and no experiment, as a project's first tracked
    run makes it before it adds its experiment, made once per run for every test worker: MLflow
    creates the tables in about 2.8 s. (The test of a training on two processes tracks into a
    store its run makes: tests/test_tracking.py.)"""
    from mlflow import MlflowClient

    with made_once(tmp_path_factory, "empty_store") as (folder, make):
        if make:
            folder.mkdir()
            MlflowClient(f"sqlite:///{folder / 'mlflow.db'}").search_experiments()
    return folder / "mlflow.db"


@pytest.fixture
def small_dataset_project(project: Path, small_data: Path) -> Path:
    """A project copy whose data/ holds the small simulation and its dataset (SMALL_DATASET)."""
    shutil.rmtree(project / "data")
    shutil.copytree(small_data, project / "data")
    return project
