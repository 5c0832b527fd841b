"""Experiment tracking: kedro runs read back from the MLflow store through `MlflowClient`."""

import json
import logging
from pathlib import Path

import pytest
import yaml
from mlflow import MlflowClient

from depth_denoise.commands import main
from depth_denoise.frames import FrameStore
from depth_denoise.model.network import load_network
from depth_denoise.tracking import LOCAL_STORE
from tests.helpers import SMALL_DATASET, bootstrap, run, run_artifacts, tracked, tracked_runs, with_store

TRAIN = {"max_epochs": 2, "loader_workers": 0, "batch_size": 2, "model": {"channels": 4}}


def test_the_dataset_pipeline_is_not_tracked(small_data):
    """The session's small dataset is made with tracking on (tests/conftest.py): no run, no store."""
    assert not (small_data.parent / LOCAL_STORE).exists()


@pytest.fixture
def tracked_project(small_dataset_project) -> Path:
    """The small simulation's project after `kedro run --pipeline=dataset`, with tracking turned
    on, bootstrapped: Kedro sets up logging then (once per process), before the test's log capture
    starts."""
    bootstrap()
    return tracked(small_dataset_project)


@pytest.mark.slow(seconds=25)
def test_a_training_on_two_ddp_processes_is_a_run_with_parameters_losses_and_files(tracked_project, capsys,
                                                                                   monkeypatch):
    """Two CPU processes (gloo, started by torchrun) train, rank 0 logging into the run (a tracked
    evaluation: the default pipeline's test, tests/pipelines/test_train_pipeline.py)."""
    project, models = tracked_project, tracked_project / "data" / "06_models"
    run(project, "train", {**SMALL_DATASET, "train": {**TRAIN, "devices": 2, "strategy": "ddp"}})
    client, (trained,) = tracked_runs(project)
    summary = json.loads((models / "model.json").read_text())
    assert summary["epochs"] == 2 and summary["train_samples"] == 3 and summary["test_l1_mm"] > 0
    assert json.loads((models / "launch" / "request.json").read_text())["params"]["devices"] == 2
    assert load_network(models / "best.ckpt")[0].channels == 4

    assert trained.info.status == "FINISHED" and trained.data.tags["kedro.pipeline"] == "train"
    assert trained.data.params["train.model.channels"] == "4" and trained.data.params["train.max_epochs"] == "2"
    assert trained.data.params["train.devices"] == "2"
    assert "evaluate.bootstrap.samples" not in trained.data.params  # only the sections its pipeline reads
    for name, count in (("train/loss_epoch", 2), ("lr-Adam", 2), ("val/loss", 3)):  # per epoch; val/loss once
        assert len(client.get_metric_history(trained.info.run_id, name)) == count, name  # more: the best checkpoint
    assert summary["tracking_run"] == trained.info.run_id
    assert trained.data.metrics["train/best_val_loss"] == pytest.approx(summary["best_val_loss"])
    masked = FrameStore(project / "data" / "03_masked" / "frames.zarr")
    assert trained.data.tags["store.masked_frames"] == masked.store_id
    assert {"06_models/best.ckpt", "06_models/model.json", "08_reporting/loss_curve.png"} <= run_artifacts(
        client, trained.info.run_id)

    monkeypatch.chdir(project)  # the commands work in the project's folder
    assert main(["export", "--format", "torchscript"]) == 0  # ONNX's export takes seconds more: test_export's
    assert "06_models/denoiser.pt" in run_artifacts(client, trained.info.run_id)
    capsys.readouterr()
    assert main(["runs"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["run", "started", "pipeline", "status"] and len(lines) == 2
    assert lines[1].startswith(trained.info.run_id[:8]) and f"{summary['best_val_loss']:.2f}" in lines[1]


@pytest.mark.slow(seconds=5)
def test_a_search_is_a_parent_run_with_a_child_run_per_trial(tracked_project, empty_store):
    with_store(tracked_project, empty_store)
    hpo = {"trials": 2, "max_epochs": 1, "space": {"channels": [4], "image_scale": [0.25]}}
    run(tracked_project, "hpo", {**SMALL_DATASET, "train": TRAIN, "hpo": hpo})
    client, runs = tracked_runs(tracked_project)
    parents = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    children = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parents[0].info.run_id]
    assert len(parents) == 1 and len(children) == 2 and len(runs) == 3
    assert parents[0].data.params["hpo.trials"] == "2" and parents[0].data.metrics["hpo/trials"] == 2
    assert sorted(child.data.params["trial"] for child in children) == ["0", "1"]
    for child in children:
        assert child.info.status == "FINISHED" and "trial.learning_rate" in child.data.params
        assert child.data.metrics["val_l1_mm"] > 0  # the epoch's validation, then the best checkpoint's:
        assert len(client.get_metric_history(child.info.run_id, "val/loss")) == 2
    best = yaml.safe_load((tracked_project / "data" / "06_models" / "best_params.yml").read_text())
    assert parents[0].data.metrics["hpo/best_val_l1_mm"] == pytest.approx(best["val_l1_mm"])


@pytest.mark.slow(seconds=5)
def test_an_unreachable_tracking_server_is_one_warning_and_the_run_goes_on(tracked_project, caplog):
    params = {**SMALL_DATASET, "train": {**TRAIN, "max_epochs": 1},
              "tracking": {"uri": "http://127.0.0.1:9"}}  # nothing listens on the discard port
    with caplog.at_level(logging.WARNING):
        run(tracked_project, "train", params)
    warnings = [record for record in caplog.records if record.name.startswith("depth_denoise.tracking")]
    assert len(warnings) == 1 and "http://127.0.0.1:9" in warnings[0].getMessage()
    assert "not tracked" in warnings[0].getMessage() and "\n" not in warnings[0].getMessage()
    summary = json.loads((tracked_project / "data" / "06_models" / "model.json").read_text())
    assert summary["epochs"] == 1 and "tracking_run" not in summary
    assert not (tracked_project / LOCAL_STORE).exists()

    run(tracked_project, "train", {**params, "tracking": {"enabled": False}})  # off: no warning, no store
    assert len([r for r in caplog.records if r.name.startswith("depth_denoise.tracking")]) == 1
    assert not (tracked_project / LOCAL_STORE).exists()


def test_more_figures_than_one_mlflow_call_takes_all_arrive_and_a_failing_store_warns_once(tmp_path, caplog,
                                                                                          empty_store):
    from depth_denoise.tracking import TrackingParams, end_run, start_run

    tracked = start_run(TrackingParams(), with_store(tmp_path, empty_store), "batches", {})
    params = {f"p{index}": index for index in range(250)}  # MLflow takes 100 parameters per call ...
    metrics = {f"m{index}": index / 2 for index in range(1200)}  # ... and 1000 metrics
    tracked.log_params(params)
    tracked.log_metrics(metrics, step=3)
    tracked.set_tags({f"t{index}": index for index in range(150)})
    run = MlflowClient(tracked.store).get_run(tracked.run_id)
    assert run.data.params == {key: str(value) for key, value in params.items()}
    assert run.data.metrics == metrics
    assert {f"t{index}": str(index) for index in range(150)}.items() <= run.data.tags.items()
    end_run("FINISHED")
    assert MlflowClient(tracked.store).get_run(tracked.run_id).info.status == "FINISHED"

    with caplog.at_level(logging.WARNING, logger="depth_denoise.tracking"):
        tracked.log_params({"p0": "changed"})  # MLflow refuses to change a logged parameter
        tracked.log_metrics({"late": 1.0})
    warnings = [record.getMessage() for record in caplog.records if record.name == "depth_denoise.tracking"]
    assert len(warnings) == 1 and "logging parameters failed" in warnings[0] and tracked.failed
    assert "late" not in MlflowClient(tracked.store).get_run(tracked.run_id).data.metrics


def test_only_the_process_of_global_rank_zero_logs_the_training_to_the_run(tmp_path, monkeypatch):
    """Another rank's MLflow logger would log nothing, yet import MLflow and open the store."""
    from pytorch_lightning.loggers import CSVLogger, MLFlowLogger
    from pytorch_lightning.utilities import rank_zero_only

    from depth_denoise.model.training import training_loggers
    from depth_denoise.tracking import TrackedRun

    tracked = TrackedRun(store="http://127.0.0.1:9", run_id="0123", experiment_id="1")  # never reached here
    for rank, kinds in ((1, [CSVLogger]), (0, [CSVLogger, MLFlowLogger])):
        monkeypatch.setattr(rank_zero_only, "rank", rank)
        assert [type(each) for each in training_loggers(tmp_path, tracked)] == kinds
    assert [type(each) for each in training_loggers(tmp_path, None)] == [CSVLogger]
