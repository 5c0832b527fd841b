"""The refinement head against the fixed band, on the first point of the learning curve.

Runs in the project copy `bench/scaling.py` left (its simulated data and tracking store):
`kedro run --from-nodes split` with its first point's training frames and conf/base's width,
plus `train.model.refine_channels` REFINE_CHANNELS and `train.loss_region` trusted, one tracked
run in the experiment `bench_scaling`; the figures are read back from that run and from the
learning curve's run of the same frames without a head: the deployed chain's IT/OT on the
evaluated pixels and on the trusted region, its ablations, and the paired MSE difference against
`no_refinement` (what the head adds), test split and unseen objects.
Usage: python bench/refine.py (after python bench/scaling.py)
"""

from __future__ import annotations

import subprocess
import sys

from mlflow import MlflowClient

from common import KEDRO, Record
from depth_denoise.config import load_parameters
from depth_denoise.tracking import TrackingParams
from scaling import COPY, EXPERIMENT, FRAMES, SPLITS, add_with_interval

REFINE_CHANNELS = 8


def newest(client: MlflowClient, filter_string: str) -> dict[str, float]:
    """The metrics of the newest run of EXPERIMENT that `filter_string` selects."""
    experiment = client.get_experiment_by_name(EXPERIMENT)
    runs = client.search_runs([experiment.experiment_id], filter_string=filter_string,
                              order_by=["attributes.start_time DESC"], max_results=1)
    if not runs:
        sys.exit(f"no run of {EXPERIMENT} has {filter_string}: run python bench/scaling.py first")
    return runs[0].data.metrics


def main() -> None:
    if not (COPY / "data" / "03_masked" / "frames.zarr").is_dir():
        sys.exit(f"{COPY}: no masked store: run python bench/scaling.py first")
    parameters = load_parameters(COPY / "conf")
    client = MlflowClient(TrackingParams.from_params(parameters["tracking"]).store(COPY))
    frames, channels = FRAMES[0], parameters["train"]["model"]["channels"]
    same = (f"params.`dataset.split.train_frames` = '{frames}' and params.`train.model.channels` = '{channels}'")
    fixed = newest(client, f"{same} and params.`train.model.refine_channels` = '0'")
    params = (f"dataset.split.train_frames={frames},train.model.channels={channels},"
              f"train.model.refine_channels={REFINE_CHANNELS},train.loss_region=trusted,tracking.experiment={EXPERIMENT}")
    subprocess.run([str(KEDRO), "run", "--from-nodes=split", f"--params={params}"], cwd=COPY, check=True,
                   stdout=subprocess.DEVNULL)
    refined = newest(client, f"{same} and params.`train.model.refine_channels` = '{REFINE_CHANNELS}'")
    print(f"from the runs of experiment {EXPERIMENT} in {COPY}")
    record = Record("refine")
    for label, figures in (("the fixed band (refine_channels 0, loss region paper)", fixed),
                           (f"a {REFINE_CHANNELS}-channel head (loss region trusted)", refined)):
        where = f"{frames} training frames, {channels} channels, {label}"
        for split, name in SPLITS:
            add_with_interval(record, f"{where}: deployed chain's IT/OT, {name}", figures,
                              f"{split}/deployed/it_ot_percent", "%")
            record.add(f"{where}: deployed chain's IT/OT on the trusted region, {name}",
                       figures[f"{split}/trusted/deployed/it_ot_percent"], "%")
            for ablation in ("fine_band_only", "network_no_band", "no_refinement"):
                if f"{split}/ablations/{ablation}/it_ot_percent" in figures:
                    record.add(f"{where}: {ablation}'s IT/OT, {name}",
                               figures[f"{split}/ablations/{ablation}/it_ot_percent"], "%")
    for split, name in SPLITS:
        add_with_interval(record, f"the head's run: deployed − no_refinement, mean MSE difference, {name}", refined,
                          f"{split}/deployed/vs/no_refinement/mse_diff_mean_mm2", "mm²")
    record.save()


if __name__ == "__main__":
    main()
