"""Numba's cached kernels of the package, compiled into src/ before any test copies the project
(__pycache__ included): the alignment's warps and surface renderer, the augmentation's hole
filling, the mask's support plane and DBSCAN. Without them every process of a fresh clone's
project copies (kedro run, a stage's pool server, Dask's workers) compiles them again, about
14 CPU-s each. `python -m tests.kernels MARKER` compiles them beside the test workers of
`pytest -n` (tests/conftest.py), then writes MARKER: "ok", or the error."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from depth_denoise.config import load_parameters
from depth_denoise.files import atomic_file
from depth_denoise.geometry import Camera
from depth_denoise.geometry.projection import warp_checked, warp_within
from depth_denoise.masking.dbscan import dbscan
from depth_denoise.masking.mask import MaskParams, support_plane

PROJECT = Path(__file__).resolve().parents[1]  # tests.helpers' too: importing it would import Kedro's session


def compile_kernels() -> None:
    """Each kernel called once on a tiny input: Numba compiles it into its cache in src/, or loads
    it from there."""
    camera = Camera(width=8, height=6, fx=8.0, fy=8.0, cx=3.5, cy=2.5)
    depth = np.full(camera.shape, 500.0, np.float32)
    for colors in (np.zeros((*camera.shape, 3), np.uint8), None):
        for warp in (warp_within, warp_checked):
            warp(depth, camera, camera, np.eye(4), colors)
    points = np.random.default_rng(0).uniform(0, 1, (50, 3)) * [1, 1, 0.01]
    support_plane(points, MaskParams.from_params(load_parameters(PROJECT / "conf")["dataset"]["mask"]))
    dbscan(points, 0.1, 3)


def main(marker: Path) -> None:
    try:
        compile_kernels()
        outcome = "ok"
    except Exception as error:  # the test processes compile them, and show the error
        outcome = repr(error)
    with atomic_file(marker) as file:
        file.write(outcome.encode())


if __name__ == "__main__":
    main(Path(sys.argv[1]))
