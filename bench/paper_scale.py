"""The paper's scale on this machine: `--env paper` on N full-size frames, extrapolated to 1024.

Simulates N full-size scenes (`--env paper`, no unseen ones) in a scratch copy of the project's
configuration, runs the dataset pipeline stage by stage (every core, K = 50), and prints each
stage's time and each data folder's size, measured and extrapolated to the paper's 1024 frames
(and the 16 unseen ones of `--env paper`): per-frame stages and folders scale with the frames, the
augmentation with the training pairs. Kedro's start, measured on the split node, is counted once
per stage, not per frame.

    python bench/paper_scale.py [N]   # N >= 32 (default 32)
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import KEDRO, Record, parameters
from depth_denoise.augmentation import split_frame_ids

ROOT = Path(__file__).resolve().parents[1]
PAPER_FRAMES = 1024
STAGES = ("calibrate", "align", "mask", "mask_overlays", "split", "augment", "augmentation_figures")
GOAL_HOURS, GOAL_GB = 1.5, 60.0


def kedro(project: Path, *args: str) -> float:
    """Seconds that `kedro run --env paper ARGS` takes in `project`."""
    start = time.perf_counter()
    done = subprocess.run([str(KEDRO), "run", "--env", "paper", *args], cwd=project,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          env={**os.environ, "KEDRO_DISABLE_TELEMETRY": "true"})
    if done.returncode:
        raise SystemExit(f"kedro run --env paper {' '.join(args)} failed:\n{done.stderr[-3000:]}")
    return time.perf_counter() - start


def size_gb(path: Path) -> float:
    return sum(file.stat().st_size for file in path.rglob("*") if file.is_file()) / 1e9


def train_sources(frames: int) -> int:
    """Training frames of `--env paper`'s split of `frames` frames."""
    fractions = parameters("dataset", "paper")["split"]["fractions"]
    return len(split_frame_ids([f"{index:05d}" for index in range(frames)], fractions, 0)["train"])


def main(frames: int) -> None:
    if frames < 32:
        raise SystemExit("bench/paper_scale.py: measure at least 32 frames")
    unseen = parameters("simulate", "paper")["num_unseen_frames"]
    k = parameters("dataset", "paper")["augment"]["num_augmentations"]
    frame_ratio = (PAPER_FRAMES + unseen) / frames
    pair_ratio = train_sources(PAPER_FRAMES) / train_sources(frames)
    with tempfile.TemporaryDirectory() as tmp:
        project = Path(tmp)
        shutil.copytree(ROOT / "conf", project / "conf", ignore=shutil.ignore_patterns("local"))
        (project / "conf" / "local").mkdir()
        shutil.copy(ROOT / "pyproject.toml", project)
        (project / "src").mkdir()  # Kedro wants one; the package comes from the installed project
        simulate = kedro(project, "--pipeline=simulate",
                         f"--params=simulate.num_frames={frames},simulate.num_unseen_frames=0")
        record = Record("paper_scale")
        run = f"--env paper, {frames} full-size frames, K = {k}, {os.cpu_count()} cores"
        record.add(f"{run}: simulating them (not part of the dataset pipeline)", simulate, "s")
        seconds = {stage: kedro(project, "--pipeline=dataset", f"--nodes={stage}") for stage in STAGES}
        start = seconds["split"]  # Kedro's start: the split node's own work is a few milliseconds
        total = 0.0
        for stage, measured in seconds.items():
            ratio = pair_ratio if stage == "augment" else frame_ratio if stage in ("align", "mask") else 1.0
            scaled = start + (measured - start) * ratio
            total += scaled
            record.add(f"{run}: the {stage} node, measured", measured, "s")
            record.add(f"the {stage} node, extrapolated to 1024 frames", scaled / 60, "min")
        record.add(f"the dataset pipeline, extrapolated to 1024 frames (goal ≤ {GOAL_HOURS} h)", total / 3600, "h")
        data = project / "data"
        folders = {"01_raw/frames": frame_ratio, "01_raw/ground_truth": frame_ratio, "01_raw/calibration": 1.0,
                   "02_aligned": frame_ratio, "03_masked": frame_ratio, "04_augmented": pair_ratio,
                   "05_model_input": 1.0, "08_reporting": 1.0}
        disk = 0.0
        for folder, ratio in folders.items():
            measured = size_gb(data / folder)
            disk += measured * ratio
            record.add(f"data/{folder}, extrapolated to 1024 frames", measured * ratio, "GB")
        record.add(f"the data tree, extrapolated to 1024 frames (goal ≤ {GOAL_GB:.0f} GB)", disk, "GB")
        pairs = train_sources(frames) * (k + 1)
        record.add("an augmented pair on disk", size_gb(data / "04_augmented") * 1e3 / pairs, "MB")
        record.save()


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 32)
