"""Nodes of the simulate pipeline."""

from __future__ import annotations

from typing import Any

from depth_denoise.frames.raw import RawPairStream
from depth_denoise.parallel import ordered_map, resolve_workers
from depth_denoise.rig.simulated import SimulatedRig


def simulate_frames(
    simulate: dict[str, Any], rig: dict[str, Any], workers: int | None
) -> tuple[RawPairStream, dict[str, Any]]:
    """Render `simulate.num_frames` raw pairs (streamed to data/01_raw/frames) and the cameras
    they were rendered with (data/01_raw/rig.yml)."""
    simulated = SimulatedRig.from_params(simulate, rig)
    pairs = ordered_map(simulated.render, range(len(simulated.frame_ids)), resolve_workers(workers, "simulate.workers"))
    return RawPairStream(simulated.frame_ids, pairs), simulated.recorded_rig()
