"""What the benchmarks share: the project's parameters, one core, peak memory, and the record of
their figures."""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from depth_denoise.config import load_parameters

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"
RESULTS = ROOT / "bench" / "results"
#: the project environment's `kedro` command
KEDRO = Path(sys.executable).with_name("kedro")


def parameters(name: str, env: str | None = None) -> dict:
    """The parameter section `name` as `kedro run --env env` reads it (conf/local over conf/base
    by default)."""
    return load_parameters(CONF, env)[name]


def median_ms(function: Callable[[], object], repeats: int) -> float:
    """The median milliseconds of `repeats` calls of `function`, after one call that warms up."""
    function()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def mask_channel(train: dict) -> bool:
    """Whether the model of the `train` section takes a mask channel (`TrainParams.mask_channel`)."""
    from depth_denoise.model.params import TrainParams

    return TrainParams.from_params(train).mask_channel


def untrained_checkpoint(train: dict, path: Path) -> Path:
    """A Lightning checkpoint at `path` of an untrained model of the `train` section (what latency
    is measured with: it does not depend on the weights), with a mask channel unless its
    `input_mask` is none."""
    import pytorch_lightning as pl

    from depth_denoise.model.module import DenoiseModule

    trainer = pl.Trainer(logger=False, enable_checkpointing=False, enable_progress_bar=False)
    trainer.strategy.connect(DenoiseModule(**train["model"], mask_channel=mask_channel(train)))
    trainer.save_checkpoint(path)
    return path


def one_core() -> None:
    """Pin this process to one core."""
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def peak_memory_mb() -> float:
    """This process's peak resident memory (VmHWM; unlike ru_maxrss it is not inherited)."""
    status = Path("/proc/self/status").read_text()
    return int(next(line for line in status.splitlines() if line.startswith("VmHWM")).split()[1]) / 1024


class Record:
    """The figures of one bench run, printed as they come and kept in `bench/results/<name>.json`
    with the commit, the date, the machine and the command (`bench/report.py` renders the docs'
    tables from these records)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.figures: list[dict] = []

    def add(self, figure: str, value: float, unit: str) -> None:
        """One figure (`value` in `unit`; "" for a count or a ratio), printed now."""
        self.figures.append({"figure": figure, "value": float(value), "unit": unit})
        print(f"  {figure}: {value:.4g} {unit}".rstrip())

    def save(self, **extra: object) -> Path:
        """Write the record, with `extra` keys beside its figures (to a temporary name, then
        renamed); its path."""
        RESULTS.mkdir(exist_ok=True)
        record = {"bench": self.name, "commit": _commit(), "date": time.strftime("%Y-%m-%d %H:%M %Z"),
                  "machine": machine(), "command": " ".join(["python", *sys.argv]), "figures": self.figures,
                  **extra}
        path = RESULTS / f"{self.name}.json"
        partial = path.with_suffix(".json.partial")
        partial.write_text(json.dumps(record, indent=1) + "\n")
        os.replace(partial, path)
        print(f"figures in {path}")
        return path


def machine() -> dict:
    """This machine: its cores, CPU model, widest vector instructions (numpy's, OpenCV's and
    torch's kernels differ by them, and so do the last bits of their results) and GPU (None
    without CUDA)."""
    import torch

    lines = Path("/proc/cpuinfo").read_text().splitlines()
    cpu = next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")), "unknown")
    flags = set(next((line.split(":", 1)[1].split() for line in lines if line.startswith("flags")), []))
    simd = next((name for flag, name in (("avx512f", "AVX-512"), ("avx2", "AVX2")) if flag in flags), "SSE")
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else None
    # the machine's cores, whatever a bench pinned itself to
    return {"cores": os.cpu_count(), "cpu": cpu, "simd": simd, "gpu": gpu}


def _commit() -> str:
    """The checked-out commit, "+" appended where tracked files differ from it."""
    from depth_denoise.tracking import git_commit

    return git_commit(ROOT) or "unknown"
