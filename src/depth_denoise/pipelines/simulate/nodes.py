"""Nodes of the simulate pipeline: the simulated rig → data/01_raw."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from depth_denoise.files import NpzStream
from depth_denoise.parallel import Parallel
from depth_denoise.rig.simulated import SimulatedRig


def _stream(simulated: SimulatedRig, names: list[str], items: Iterable[dict[str, np.ndarray]]) -> NpzStream:
    """The files of a data/01_raw folder, marked as the simulator's (others' are not replaced)."""
    return NpzStream(names, items, writer="simulate", overwrite=simulated.params.overwrite)


def _rig(simulate: dict[str, Any], rig: dict[str, Any], board: dict[str, Any]) -> tuple[SimulatedRig, Parallel]:
    """The simulated rig and where its frames render (`simulate.workers` processes or the
    `simulate.cluster`; the files are written here as the results come back), refused up front,
    before any node renders, when that many frames at once would not fit in memory."""
    simulated = SimulatedRig.from_params(simulate, rig, board)
    parallel = Parallel.from_params(simulated.params.workers, simulated.params.cluster, "simulate")
    simulated.check_memory(parallel.workers)
    return simulated, parallel


def simulate_frames(
    simulate: dict[str, Any], rig: dict[str, Any], board: dict[str, Any]
) -> tuple[NpzStream, dict[str, Any]]:
    """Render `simulate.num_frames` raw pairs (streamed to data/01_raw/frames) and the cameras
    they were rendered with (data/01_raw/rig.yml)."""
    simulated, parallel = _rig(simulate, rig, board)
    pairs = parallel.map(simulated.render, range(len(simulated.frame_ids)))
    return _stream(simulated, simulated.frame_ids, (pair.arrays() for pair in pairs)), simulated.recorded_rig()


def simulate_calibration(simulate: dict[str, Any], rig: dict[str, Any], board: dict[str, Any]) -> NpzStream:
    """Render `simulate.num_calibration_frames` captures of the ChArUco board
    (data/01_raw/calibration)."""
    simulated, parallel = _rig(simulate, rig, board)
    pairs = parallel.map(simulated.render_calibration, range(len(simulated.calibration_ids)))
    return _stream(simulated, simulated.calibration_ids, (pair.arrays() for pair in pairs))


def simulate_ground_truth(
    simulate: dict[str, Any], rig: dict[str, Any], board: dict[str, Any]
) -> tuple[NpzStream, dict[str, Any]]:
    """Noise-free LQ depth, object masks and ids of every frame, and the true extrinsic
    (data/01_raw/ground_truth: for the evaluation only)."""
    simulated, parallel = _rig(simulate, rig, board)
    truths = parallel.map(simulated.ground_truth, range(len(simulated.frame_ids)))
    return _stream(simulated, simulated.frame_ids, truths), {"T_lq_from_hq": simulated.T_lq_from_hq.tolist()}
