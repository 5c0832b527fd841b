"""What the benchmarks share: the project's parameters, one core, peak memory."""

from __future__ import annotations

import os
from pathlib import Path

import yaml

CONF = Path(__file__).resolve().parents[1] / "conf"


def parameters(name: str, env: str = "base") -> dict:
    """The `name` section of conf/<env>/parameters_<name>.yml ({} when the file is absent)."""
    path = CONF / env / f"parameters_{name}.yml"
    return yaml.safe_load(path.read_text())[name] if path.exists() else {}


def one_core() -> None:
    """Pin this process to one core."""
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def peak_memory_mb() -> float:
    """This process's peak resident memory (VmHWM; unlike ru_maxrss it is not inherited)."""
    status = Path("/proc/self/status").read_text()
    return int(next(line for line in status.splitlines() if line.startswith("VmHWM")).split()[1]) / 1024
