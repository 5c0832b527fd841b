"""The three `train.input_mask` modes side by side, on the data `make demo` left in data/.

Each mode is one tracked run, `kedro run --pipelines=train,evaluate --params
train.input_mask=<mode>`, in the experiment `bench_input_mask` of the project's tracking store,
on the same split; its figures are read back from that run: the median L1 against the aligned
HQ depth (mm, 95 % interval) and IT/OT of the paper's chain (the HQ-derived mask) and of the
deployed chain (the LQ-only mask), on the test split and the unseen objects. The mode of the
configuration runs last, so data/ ends with its model and reports, as `make demo` left them.
Usage: python bench/input_mask.py
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from mlflow import MlflowClient

from common import KEDRO, Record, parameters
from depth_denoise.tracking import TrackingParams

ROOT = Path(__file__).resolve().parents[1]
MODES = ("hq", "lq", "none")
EXPERIMENT = "bench_input_mask"
CELLS = ("test/prediction", "test/deployed", "unseen/prediction", "unseen/deployed")


def tracked_run(mode: str, store: str) -> dict[str, float]:
    """Train and evaluate with `train.input_mask` `mode`; the figures of its MLflow run."""
    subprocess.run([str(KEDRO), "run", "--pipelines=train,evaluate",
                    f"--params=train.input_mask={mode},tracking.experiment={EXPERIMENT}"],
                   cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    client = MlflowClient(store)
    experiment = client.get_experiment_by_name(EXPERIMENT)
    newest = client.search_runs([experiment.experiment_id], filter_string=f"params.`train.input_mask` = '{mode}'",
                                order_by=["attributes.start_time DESC"], max_results=1)[0]
    return newest.data.metrics


#: what the tables call the runs' figures
CHAINS = {"prediction": "the paper's chain (HQ-derived mask)", "deployed": "the deployed chain (LQ-only mask)"}


def main() -> None:
    tracking = TrackingParams.from_params(parameters("tracking"))
    if not tracking.enabled:
        sys.exit("bench/input_mask.py reads its figures from the tracking store, and tracking.enabled is false")
    configured = parameters("train")["input_mask"]
    order = sorted(MODES, key=lambda mode: mode == configured)  # the configured mode last
    figures = {mode: tracked_run(mode, tracking.store(ROOT)) for mode in order}
    print(f"from the runs of experiment {EXPERIMENT} in {tracking.store(ROOT)}")
    record = Record("input_mask")
    for mode in MODES:
        for name in CELLS:
            split, chain = name.split("/")
            where = f"train.input_mask {mode}, {CHAINS[chain]}, {split} split, evaluated pixels"
            record.add(f"{where}: IT/OT", figures[mode][f"{name}/it_ot_percent"], "%")
            for suffix, what in (("", "median over frames"), ("_low", "its 95 % interval's low"),
                                 ("_high", "its 95 % interval's high")):
                record.add(f"{where}: L1, {what}", figures[mode][f"{name}/l1_median_mm{suffix}"], "mm")
    record.save()


if __name__ == "__main__":
    main()
