"""Shared fixtures: the project's own configuration, small cameras, temporary project copies."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import PROJECT, parameters

os.environ["KEDRO_DISABLE_TELEMETRY"] = "true"


@pytest.fixture
def rig_params() -> dict:
    """conf/base rig parameters (full-size D435 and Zivid One+, the original extrinsic)."""
    return parameters("rig")


@pytest.fixture
def simulate_params() -> dict:
    """conf/base simulate parameters, scaled down to tiny images for speed."""
    params = parameters("simulate")
    params.update(num_frames=3, num_unseen_frames=0, resolution_scale=0.1, workers=1)
    return params


@pytest.fixture
def board_params() -> dict:
    """conf/base ChArUco board geometry."""
    return parameters("dataset")["calibration"]["board"]


@pytest.fixture
def extrinsic(rig_params: dict) -> np.ndarray:
    return np.array(rig_params["extrinsic"], dtype=float)


@pytest.fixture
def project(tmp_path: Path) -> Path:
    """A copy of the project (pyproject.toml, conf/, src/) with empty data folders."""
    root = tmp_path / "project"
    root.mkdir()
    shutil.copy(PROJECT / "pyproject.toml", root)
    shutil.copy(PROJECT / ".telemetry", root)
    shutil.copytree(PROJECT / "src", root / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    shutil.copytree(PROJECT / "conf", root / "conf", ignore=shutil.ignore_patterns("local"))
    (root / "conf" / "local").mkdir()
    for layer in ("01_raw", "02_aligned", "03_masked", "04_augmented", "05_model_input", "06_models",
                  "07_model_output", "08_reporting"):
        (root / "data" / layer).mkdir(parents=True)
    return root
