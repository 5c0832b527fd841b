"""The learning curve: the deployed chain's IT/OT against the number of training frames and the
model's width, for a user planning how many pairs to capture.

One simulated dataset (conf/base's rig, SIMULATED frames, split so that val and test keep 24
frames each) in a project copy under bench/out/scaling/; each point is one tracked run of
`kedro run --from-nodes split` with `dataset.split.train_frames` (the first n of the seeded
order: a smaller count's frames are among a larger one's) and `train.model.channels`, in the
experiment `bench_scaling` of that copy's tracking store, whose figures it reads back: IT/OT of
the deployed chain on the test split and the unseen objects with their 95 % intervals, and its
paired MSE difference against `fine_band_only` (what the network adds), on the evaluated pixels;
and against the simulated truth over the whole true mask (edges included) the deployed chain's
IT/OT and its paired MSE difference against `no_refinement` (what the refinement head adds). The
figure: docs/images/scaling.png. Usage: python bench/scaling.py
"""

from __future__ import annotations

import json
import shutil
import subprocess
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mlflow import MlflowClient  # noqa: E402

from common import KEDRO, ROOT, Record  # noqa: E402
from depth_denoise.config import load_parameters  # noqa: E402
from depth_denoise.tracking import TrackingParams  # noqa: E402

COPY = ROOT / "bench" / "out" / "scaling"
FIGURE = ROOT / "docs" / "images" / "scaling.png"
EXPERIMENT = "bench_scaling"
SIMULATED, VAL_TEST = 240, 24  # frames, and the val and test frames each: 192 left to train on
FRAMES, WIDTHS = (32, 96, 192), (4, 8, 16)  # the curve over frames at the configured width; widths at FRAMES[0]
SPLITS = (("test", "test split"), ("unseen", "unseen objects"))
TOP = 120.0  # % : the y-axis ends here (above 100 the chain is worse than its input); higher points are drawn
             # at the edge with their value
INTERVAL = (("", ""), ("_low", ", its 95 % interval's low"), ("_high", ", its 95 % interval's high"))


def project_copy() -> Path:
    """A fresh copy of the project (pyproject.toml, conf/ without local, src/) in COPY, its
    simulation sized by conf/local/parameters_scaling.yml."""
    shutil.rmtree(COPY, ignore_errors=True)
    COPY.mkdir(parents=True)
    for name in ("pyproject.toml", ".telemetry"):
        shutil.copy(ROOT / name, COPY)
    shutil.copytree(ROOT / "src", COPY / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    shutil.copytree(ROOT / "conf", COPY / "conf", ignore=shutil.ignore_patterns("local"))
    (COPY / "conf" / "local").mkdir()
    share = VAL_TEST / SIMULATED
    (COPY / "conf" / "local" / "parameters_scaling.yml").write_text(
        f"simulate:\n  num_frames: {SIMULATED}\n"
        f"dataset:\n  split:\n    fractions: [{1 - 2 * share}, {share}, {share}]\n")
    for layer in ("01_raw", "02_aligned", "03_masked", "04_augmented", "05_model_input", "06_models",
                  "07_model_output", "08_reporting", "09_tracking"):
        (COPY / "data" / layer).mkdir(parents=True)
    return COPY


def point(frames: int, channels: int, first: bool, client: MlflowClient) -> dict[str, float]:
    """Train on `frames` frames at width `channels` and evaluate (the whole pipeline the first
    time, from the split on after); the figures of its tracked run and its training seconds."""
    params = f"dataset.split.train_frames={frames},train.model.channels={channels},tracking.experiment={EXPERIMENT}"
    start = time.perf_counter()
    subprocess.run([str(KEDRO), "run", *([] if first else ["--from-nodes=split"]), f"--params={params}"],
                   cwd=COPY, check=True, stdout=subprocess.DEVNULL)
    seconds = time.perf_counter() - start
    experiment = client.get_experiment_by_name(EXPERIMENT)
    newest = client.search_runs([experiment.experiment_id], order_by=["attributes.start_time DESC"], max_results=1)[0]
    if newest.data.params.get("dataset.split.train_frames") != str(frames):
        raise RuntimeError(f"the newest run of {EXPERIMENT} is not the one with {frames} training frames")
    summary = json.loads((COPY / "data" / "06_models" / "model.json").read_text())
    return newest.data.metrics | {"run_seconds": seconds, "train_seconds": summary["train_seconds"]}


def add_with_interval(record: Record, label: str, figures: dict[str, float], key: str, unit: str) -> None:
    """`figures[key]` and its 95 % interval's ends (`<key>_low`, `<key>_high`) as three figures
    of `record`, named `label` and the end."""
    for suffix, what in INTERVAL:
        record.add(f"{label}{what}", figures[f"{key}{suffix}"], unit)


def figure(curve: dict[tuple[int, int], dict[str, float]], channels: int) -> None:
    """IT/OT (with its 95 % interval) against the training frames and against the width."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, keys, x, label in ((axes[0], [(n, channels) for n in FRAMES], FRAMES, "training frames (pairs)"),
                               (axes[1], [(FRAMES[0], w) for w in WIDTHS], WIDTHS, "channels at the first level")):
        for split, name in SPLITS:
            values = [curve[key][f"{split}/deployed/it_ot_percent"] for key in keys]
            low = [v - curve[key][f"{split}/deployed/it_ot_percent_low"] for v, key in zip(values, keys, strict=True)]
            high = [curve[key][f"{split}/deployed/it_ot_percent_high"] - v for v, key in zip(values, keys, strict=True)]
            ax.errorbar(x, values, yerr=[low, high], marker="o", capsize=4, label=f"deployed, {name}")
            for at, value in zip(x, values, strict=True):
                if value > TOP:
                    ax.annotate(f"{value:.0f} %", (at, TOP), xytext=(0, -12), textcoords="offset points",
                                ha="center", fontsize=8, color=ax.lines[-1].get_color())
            color = ax.lines[-1].get_color()
            band = [curve[key][f"{split}/ablations/fine_band_only/it_ot_percent"] for key in keys]
            ax.plot(x, band, linestyle=":", color=color, label=f"fine_band_only, {name}")
            whole = [curve[key][f"{split}/true_mask/deployed/it_ot_percent"] for key in keys]
            ax.plot(x, whole, linestyle="--", marker="s", color=color,
                    label=f"deployed, {name}, whole true mask vs truth")
        ax.set_xscale("log", base=2)
        ax.set_xticks(x, [str(value) for value in x])
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(0, TOP)
    axes[0].set_ylabel("IT/OT (%): evaluated pixels, or whole true mask")
    axes[0].set_title(f"{channels} channels")
    axes[1].set_title(f"{FRAMES[0]} training frames")
    axes[1].legend(fontsize=8)
    fig.suptitle("The deployed chain's IT/OT (95 % interval over frames) — bench/scaling.py")
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=100)
    print(f"figure: {FIGURE}")


def main() -> None:
    start = time.perf_counter()
    copy = project_copy()
    tracking = TrackingParams.from_params(load_parameters(copy / "conf")["tracking"])
    client = MlflowClient(tracking.store(copy))
    channels = load_parameters(copy / "conf")["train"]["model"]["channels"]
    keys = [(n, channels) for n in FRAMES] + [(FRAMES[0], w) for w in WIDTHS if w != channels]
    curve = {key: point(*key, first=index == 0, client=client) for index, key in enumerate(keys)}
    print(f"from the runs of experiment {EXPERIMENT} in {tracking.store(copy)}")
    record = Record("scaling")
    for (frames, width), figures in curve.items():
        where = f"{frames} training frames, {width} channels"
        for split, name in SPLITS:
            add_with_interval(record, f"{where}: deployed chain's IT/OT, {name}", figures,
                              f"{split}/deployed/it_ot_percent", "%")
            record.add(f"{where}: fine_band_only's IT/OT, {name}",
                       figures[f"{split}/ablations/fine_band_only/it_ot_percent"], "%")
            add_with_interval(record, f"{where}: deployed − fine_band_only, mean MSE difference, {name}", figures,
                              f"{split}/deployed/vs/fine_band_only/mse_diff_mean_mm2", "mm²")
            whole = f"{name}, against the truth over the whole true mask"
            add_with_interval(record, f"{where}: deployed chain's IT/OT, {whole}", figures,
                              f"{split}/true_mask/deployed/it_ot_percent", "%")
            add_with_interval(record, f"{where}: deployed − no_refinement, mean MSE difference, {whole}", figures,
                              f"{split}/true_mask/deployed/vs/no_refinement/mse_diff_mean_mm2", "mm²")
        record.add(f"{where}: training", figures["train_seconds"], "s")
        record.add(f"{where}: kedro run", figures["run_seconds"], "s")
    figure(curve, channels)
    record.add("the whole bench", time.perf_counter() - start, "s")
    record.save()


if __name__ == "__main__":
    main()
