"""Helpers shared by the test files: the project's parameters and Kedro runs on a project copy
(the synthetic scenes are tests/scenes.py)."""

from __future__ import annotations

import copy
import fcntl
import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project

from depth_denoise.config import load_parameters
from depth_denoise.errors import user_error
from depth_denoise.tracking import LOCAL_STORE

PROJECT = Path(__file__).resolve().parents[1]

#: the D435's IR pair at a third of its size for the pipeline tests' simulations (a ninth of the
#: matching's time); tests of the sensor itself use conf/base's
SMALL_IMAGERS = {"imager": {"width": 424, "height": 240, "fx": 212.0, "fy": 212.0, "cx": 211.5, "cy": 119.5},
                 "projector": {"dot_sigma_px": 0.7}, "matcher": {"num_disparities": 48, "block_size": 7}}
TINY = {"num_frames": 3, "num_calibration_frames": 0, "num_unseen_frames": 0, "resolution_scale": 0.1, "workers": 1,
        "active_stereo": SMALL_IMAGERS}
#: the simulate parameters of the session's simulations (`tiny_raw`, `small_raw` in conftest.py)
SIMULATIONS = {"tiny": TINY, "small": {**TINY, "num_frames": 6, "resolution_scale": 0.25}}
#: the dataset parameters of the session's small dataset (`small_dataset_project`): split, no augmentation
SMALL_DATASET = {"dataset": {"workers": 1, "augment": {"num_augmentations": 0},
                             "split": {"fractions": [0.5, 0.17, 0.33]}}}
NOISE_FREE = {
    "lq_model": "additive",
    "additive": {"subpixel": 0.0, "waviness_px": 0.0, "dropout": 0.0, "projector_shadow_dropout": 0.0,
                 "multipath_mm": 0.0, "material_bias_mm": {m: [0.0, 0.0] for m in (
                     "default", "cardboard", "metal", "wood", "ceramic", "plastic", "fruit", "foam")}},
    "hq_noise": {"sigma_mm": 0.0, "dropout": 0.0},
}



#: what `conftest.copy_project` writes to turn a project copy's tracking off
TRACKING_OFF = Path("conf") / "local" / "parameters_tracking.yml"


def tracked(project: Path) -> Path:
    """`project`, a `conftest.copy_project` copy, with its runs tracked as conf/base configures."""
    (project / TRACKING_OFF).unlink()
    return project


def with_store(project: Path, store: Path) -> Path:
    """`project`'s local MLflow store (`tracking.LOCAL_STORE`) a copy of `store` (conftest's
    `empty_store`), not one its first tracked run makes."""
    (project / LOCAL_STORE).parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(store, project / LOCAL_STORE)
    return project


def tracked_runs(project: Path) -> tuple[Any, list]:
    """An `MlflowClient` of the tracked `project`'s local store and its runs, oldest first."""
    from mlflow import MlflowClient  # imported here: the controller of `pytest -n` runs no test

    client = MlflowClient(f"sqlite:///{project / LOCAL_STORE}")
    experiment = client.get_experiment_by_name("depth_denoise")
    return client, client.search_runs([experiment.experiment_id], order_by=["attributes.start_time ASC"])


def run_artifacts(client: Any, run_id: str, folder: str = "") -> set[str]:
    """The paths of every file the run `run_id` of `client`'s store holds under `folder`."""
    files = set()
    for entry in client.list_artifacts(run_id, folder or None):
        files |= run_artifacts(client, run_id, entry.path) if entry.is_dir else {entry.path}
    return files


def with_small_imagers(simulate: dict) -> dict:
    """The simulate parameters `simulate` with the D435's IR pair of SMALL_IMAGERS."""
    stereo = simulate["active_stereo"]
    return {**simulate, "active_stereo": {**stereo, **{key: {**stereo[key], **value}
                                                      for key, value in SMALL_IMAGERS.items()}}}


@cache
def _project_parameters() -> dict:
    return load_parameters(PROJECT / "conf")  # OmegaConf takes about 0.08 s: once per test process


def parameters(name: str) -> dict:
    """The project's parameter section `name`, read as `kedro run` reads it (a copy: tests change it)."""
    return copy.deepcopy(_project_parameters()[name])


@cache
def bootstrap() -> None:
    """Kedro's project set-up, once per test process: every project copy has the same package and
    settings.py, and the set-up reads the settings with dynaconf, which walks the whole call stack
    (about 0.9 s under pytest)."""
    bootstrap_project(PROJECT)


#: what `run` passes unless the test's own `params` set it: one figure of each kind where conf/base
#: draws several (4 mask overlays, 3 augmentations, 3 error maps; a PNG costs about 0.4 s), the
#: bilateral baseline's window 11 px wide, not 41 (a fifteenth of its time: about 0.4 s a frame of
#: 480x270 on one thread), and 200 bootstrap resamples for the intervals, not 2000
QUICK = {"dataset": {"mask_overlays": 1, "augmentation_figures": 1},
         "evaluate": {"error_maps": 1, "baselines": {"bilateral": {"diameter_px": 11}}, "bootstrap": {"samples": 200}}}


def run(project: Path, pipeline: str, params: dict | None = None, nodes: list[str] | None = None,
        to_outputs: list[str] | None = None) -> None:
    """`kedro run --pipeline <pipeline>` of `project` in this process, with the runtime `params`
    over QUICK."""
    params = params or {}
    runtime = {**params, **{section: {**quick, **params.get(section, {})} for section, quick in QUICK.items()}}
    bootstrap()
    with KedroSession.create(project_path=project, runtime_params=runtime) as session:
        session.run(pipeline_name=pipeline, node_names=nodes, to_outputs=to_outputs)


def one_line_user_error(raised: pytest.ExceptionInfo) -> str:
    """The message of the user-facing error behind the exception `raised` (`errors.user_error`:
    the one line `kedro run` prints of it), checked to be there and one line."""
    error = user_error(raised.value)
    assert error is not None and "\n" not in str(error), repr(raised.value)
    return str(error)


def run_beside(project: Path, other: Path, pipeline: str) -> None:
    """`kedro run --pipeline <pipeline>` in the project `other` as its own process and, once it
    runs its first node, `run(project, pipeline)` here at the same time (two machines at once);
    both read their parameters from their conf/local. Raises with the command's output if it
    fails. The output goes to a file (other/run.log): a pipe nobody reads while this process runs
    would fill and stall the command."""
    log = other / "run.log"
    with log.open("w") as out:
        process = subprocess.Popen([str(Path(sys.executable).with_name("kedro")), "run", "--pipeline", pipeline],
                                   cwd=other, stdout=out, stderr=subprocess.STDOUT, text=True)
    while process.poll() is None and "Running node" not in log.read_text():
        time.sleep(0.05)
    run(project, pipeline)
    process.wait(timeout=600)
    assert process.returncode == 0, log.read_text()[-5000:]


@contextmanager
def made_once(tmp_path_factory: pytest.TempPathFactory, name: str) -> Iterator[tuple[Path, bool]]:
    """A folder `name` shared by every test worker of this run (`pytest -n`), and whether the
    caller must make its contents: the first worker to come does, under a lock the others wait on."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if "PYTEST_XDIST_WORKER" in os.environ else base  # the run's folder, above the workers'
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = root / name / ".made"
        yield root / name, not done.exists()
        (root / name).mkdir(exist_ok=True)
        done.touch()


#: an environment (conf/<name>/parameters.yml) whose LQ camera is 40x30, for frames `lq_png_pair` writes
SMALL_RIG = "rig: {lq: {width: 40, height: 30, fx: 30.0, fy: 30.0, cx: 19.5, cy: 14.5}}\n"


def save_checkpoint(module: Any, path: Path) -> Path:
    """`path`: the `DenoiseModule` `module` (untrained, or as the test set it) saved as training
    saves a checkpoint (Lightning's file)."""
    # imported here, not above: the controller of `pytest -n` loads this file through conftest.py
    # and runs no test (Lightning takes it 4.5 s)
    import pytorch_lightning as pl

    trainer = pl.Trainer(max_epochs=1, logger=False, enable_checkpointing=False, enable_progress_bar=False)
    trainer.strategy.connect(module)
    trainer.save_checkpoint(path)
    return path


def trained_project(project: Path) -> Path:
    """A project copy holding an (untrained) model as data/06_models/best.ckpt + model.json."""
    from depth_denoise.model.module import DenoiseModule

    models = project / "data" / "06_models"
    save_checkpoint(DenoiseModule(channels=4), models / "best.ckpt")
    (models / "model.json").write_text(json.dumps({"checkpoint": "best.ckpt", "image_scale": 0.25}))
    return project


def lq_png_pair(folder: Path, frame_id: str, size: tuple[int, int] = (40, 30), gray: int = 0) -> None:
    """`<frame_id>_color.png` (uniform `gray`) and `<frame_id>_depth.png` (800 mm) of `size`
    (width, height) in `folder`, as RealSense tools save an LQ frame."""
    folder.mkdir(exist_ok=True)
    cv2.imwrite(str(folder / f"{frame_id}_color.png"), np.full((size[1], size[0], 3), gray, np.uint8))
    cv2.imwrite(str(folder / f"{frame_id}_depth.png"), np.full((size[1], size[0]), 800, np.uint16))
