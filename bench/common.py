"""What the benchmarks share: the project's parameters, one core, peak memory."""

from __future__ import annotations

import os
from pathlib import Path

from depth_denoise.config import load_parameters

CONF = Path(__file__).resolve().parents[1] / "conf"


def parameters(name: str, env: str | None = None) -> dict:
    """The parameter section `name` as `kedro run --env env` reads it (conf/local over conf/base
    by default)."""
    return load_parameters(CONF, env)[name]


def one_core() -> None:
    """Pin this process to one core."""
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def peak_memory_mb() -> float:
    """This process's peak resident memory (VmHWM; unlike ru_maxrss it is not inherited)."""
    status = Path("/proc/self/status").read_text()
    return int(next(line for line in status.splitlines() if line.startswith("VmHWM")).split()[1]) / 1024
