import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import optuna
import pytest

from depth_denoise.commands import main
from depth_denoise.frames import FrameStore
from depth_denoise.geometry import box_mask
from depth_denoise.model.network import load_network
from tests.helpers import QUICK, SMALL_DATASET, TINY, parameters, run, run_artifacts, tracked, tracked_runs, with_store

METRIC_MAP = {"l1", "l1_0_10", "l1_10_20", "l1_20_inf", "mse", "rmse"}


def denoised(data: Path, raw: dict) -> dict:
    """What `kedro run --pipeline=predict` wrote of the LQ-only frame `a` (the raw frame `raw`'s LQ
    images) in `data`, checked: the frame's size, at least 99 % as many depths as the LQ depth has."""
    written = dict(np.load(data / "07_model_output" / "denoised" / "a.npz"))
    assert written["depth"].shape == raw["lq_depth"].shape
    assert np.isfinite(written["depth"]).sum() >= np.isfinite(raw["lq_depth"]).sum() * 0.99
    return written


@pytest.mark.slow(seconds=20)
def test_the_default_pipeline_trains_a_checkpoint_and_evaluates_it(project, empty_store, monkeypatch, capsys):
    """`kedro run` as conf/base has it, tracked: one MLflow run of the training and the evaluation
    (tests/test_tracking.py: a training on two processes, a search)."""
    params = {
        "simulate": {**TINY, "num_frames": 6, "num_unseen_frames": 2, "resolution_scale": 0.25},
        "dataset": {"workers": 1, "augment": {"num_augmentations": 1}, "split": {"fractions": [0.5, 0.17, 0.33]}},
        "train": {"max_epochs": 2, "loader_workers": 0, "batch_size": 2,
                  "model": {"channels": 4, "refine_channels": 4}, "detail_threshold_mm": 3.5},
    }
    run(with_store(tracked(project), empty_store), "__default__", params)
    data, models = project / "data", project / "data" / "06_models"
    # conf/base's refinement head: the augment stage writes full-size frames with the unrefined HQ
    # mask the trusted loss region is made of
    masked, augmented = (FrameStore(data / layer / "frames.zarr") for layer in ("03_masked", "04_augmented"))
    assert augmented.lq_camera.shape == masked.lq_camera.shape and augmented.has_hq_mask
    summary = json.loads((models / "model.json").read_text())
    assert summary["checkpoint"] == "best.ckpt" and summary["epochs"] == 2 and summary["train_samples"] == 6
    assert summary["test_l1_mm"] > 0 and summary["samples_per_s"] > 0
    assert summary["detail_threshold_mm"] == 3.5  # the chain that evaluate, predict and the CLI run
    network = load_network(models / "best.ckpt")[0]
    assert network.channels == 4 and network.refines
    assert not network.mask_channel and network.net.inc[0].in_channels == 4  # conf/base's input_mask none
    reporting = project / "data" / "08_reporting"
    assert (models / "logs").is_dir() and (reporting / "loss_curve.png").stat().st_size > 0

    metrics = json.loads((reporting / "metrics.json").read_text())
    split = json.loads((project / "data" / "05_model_input" / "split.json").read_text())
    assert metrics["test_frames"] == sorted(split["test"]) and metrics["compared_pixels"] > 0
    assert metrics["it_ot_percent"] > 0 and set(metrics["baselines"]) == {"bilateral", "realsense", "realsense_native"}
    maps = [metrics["input_target"], metrics["prediction_target"], *metrics["baselines"].values(),
            metrics["ground_truth"]["input"], metrics["ground_truth"]["prediction"]]
    for values in maps:
        assert METRIC_MAP <= set(values) and all({"median", "mean"} <= set(values[m]) for m in METRIC_MAP)
    assert all(values["it_ot_percent"] > 0 for values in metrics["baselines"].values())
    assert metrics["input_target"]["l1"]["mean"] == pytest.approx(summary["test_input_l1_mm"], rel=0.15)
    assert split["test_unseen"] == ["unseen_000", "unseen_001"] and metrics["unseen"]["test_frames"] == split[
        "test_unseen"]
    for section in (metrics, metrics["unseen"]):
        assert {"input_target", "prediction_target", "baselines", "it_ot_percent", "ground_truth",
                "ground_truth_full_mask"} <= set(section)
        low, high = section["prediction_target"]["l1"]["ci95"]
        assert low <= section["prediction_target"]["l1"]["median"] <= high
        assert len(section["it_ot_ci95"]) == 2 and len(section["baselines"]["bilateral"]["it_ot_ci95"]) == 2
    deployed = metrics["deployed"]  # the chain a D435 alone runs, scored on the same pixels
    assert METRIC_MAP <= set(deployed["prediction_target"]) and deployed["it_ot_percent"] > 0
    assert 0 < deployed["mask_iou"]["mean"] <= 1 and 0 < deployed["mask_iou_ground_truth"]["mean"] <= 1
    # conf/base's model takes no mask: its head denoises the LQ-only mask's bounding box (below)
    assert deployed["mask"] == "box" and "outside_lq_mask" not in deployed
    assert "l1" in deployed["ground_truth"] and "deployed" in metrics["unseen"]
    for section in (metrics, metrics["unseen"]):  # what learning adds, and what no denoiser can remove
        assert set(section["ablations"]) == {"fine_band_only", "network_no_band", "no_refinement"}
        assert set(section["deployed"]["vs"]) == {"bilateral", "realsense", "realsense_native", "fine_band_only",
                                                   "network_no_band", "no_refinement"}
        assert all(low <= values["mse_diff_mean"] <= high
                   for values in section["deployed"]["vs"].values() for low, high in [values["mse_diff_ci95"]])
        assert 0 <= section["target_floor"]["it_ot_percent"] < 100
        paper = section["paper_protocol"]  # the same, all at 0.5: fewer pixels
        assert paper["scale"] == 0.5 and 0 < paper["prediction"]["it_ot_percent"]
        regions = section["regions"]
        assert regions["edge"]["pixel_share"] + regions["interior"]["pixel_share"] == pytest.approx(1.0)
        shares = regions["edge"]["input_squared_error_share"] + regions["interior"]["input_squared_error_share"]
        assert shares == pytest.approx(1.0)
        trusted = section["target_trusted"]  # the unrefined HQ mask less the HQ's depth steps
        assert trusted["compared_pixels"] > 0 and "prediction" not in trusted
        assert {"fine_band_only", "network_no_band", "no_refinement"} == set(trusted["ablations"])
        assert trusted["deployed"]["vs"]
        assert 0 <= trusted["target_floor"]["it_ot_percent"] < 100 and 0 < trusted["pixel_ratio"] < 2
    # the whole true mask holds at least the pixels of the HQ-derived one
    full, hq_mask = metrics["ground_truth_full_mask"]["input"]["l1"], metrics["ground_truth"]["input"]["l1"]
    assert full["mean"] > 0 and hq_mask["mean"] > 0
    for section in (metrics, metrics["unseen"]):  # the deployed chain and what its head adds there, edges included
        whole = section["ground_truth_full_mask"]
        assert set(whole["ablations"]) == {"fine_band_only", "network_no_band", "no_refinement"}
        low, high = whole["deployed"]["vs"]["no_refinement"]["mse_diff_ci95"]
        assert whole["deployed"]["it_ot_percent"] > 0 and low <= whole["deployed"]["vs"]["no_refinement"][
            "mse_diff_mean"] <= high
    predictions = np.load(project / "data" / "07_model_output" / "predictions" / f"{split['test'][0]}.npz")
    assert set(predictions.files) == {"prediction", "deployed", "bilateral", "realsense", "realsense_native",
                                      "fine_band_only", "network_no_band", "no_refinement"}
    frame = masked.frame(split["test"][0])
    box = box_mask(frame.lq_mask)
    both = box & frame.mask & np.isfinite(predictions["prediction"])  # the paper's chain's depth, given the HQ mask
    assert both.sum() > 0.5 * frame.mask.sum()
    np.testing.assert_allclose(predictions["deployed"][both], predictions["prediction"][both], atol=1e-3)
    np.testing.assert_array_equal(predictions["deployed"][~box], frame.lq_depth[~box])
    assert np.isnan(predictions["prediction"][~frame.mask]).all()  # the paper's chain: inside the HQ mask only
    figures = {p.relative_to(reporting).as_posix() for p in reporting.rglob("*.png")}
    assert {"sample.png", "box_plots/target.png", "box_plots/ground_truth.png",
            f"error_maps/{split['test'][0]}.png"} <= figures

    client, (tracked_run,) = tracked_runs(project)  # the training's losses and the evaluation's figures
    assert tracked_run.info.status == "FINISHED" and tracked_run.data.tags["kedro.pipeline"] == "__default__"
    assert summary["tracking_run"] == tracked_run.info.run_id
    assert len(client.get_metric_history(tracked_run.info.run_id, "train/loss_epoch")) == 2
    figures = tracked_run.data.metrics
    assert figures["train/best_val_loss"] == pytest.approx(summary["best_val_loss"])
    assert figures["test/deployed/it_ot_percent"] == pytest.approx(deployed["it_ot_percent"])
    assert figures["unseen/deployed/it_ot_percent"] == pytest.approx(metrics["unseen"]["deployed"]["it_ot_percent"])
    bilateral = "test/baselines/bilateral/it_ot_percent"
    assert [figures[f"{bilateral}_low"], figures[f"{bilateral}_high"]] == pytest.approx(
        metrics["baselines"]["bilateral"]["it_ot_ci95"])
    assert "test/ablations/fine_band_only/it_ot_percent" in figures
    whole = metrics["ground_truth_full_mask"]["deployed"]  # against the truth over the whole true mask
    assert figures["test/true_mask/deployed/it_ot_percent"] == pytest.approx(whole["it_ot_percent"])
    assert figures["test/true_mask/deployed/vs/no_refinement/mse_diff_mean_mm2_high"] == pytest.approx(
        whole["vs"]["no_refinement"]["mse_diff_ci95"][1])
    assert tracked_run.data.tags["store.masked_frames"] == masked.store_id
    assert tracked_run.data.params["train.model.refine_channels"] == "4"
    assert tracked_run.data.params["evaluate.bootstrap.samples"] == str(QUICK["evaluate"]["bootstrap"]["samples"])
    assert tracked_run.data.params["evaluate.bootstrap.seed"] == str(
        parameters("evaluate")["bootstrap"]["seed"])  # the run's parameters: conf/base's under the runtime ones
    assert {"06_models/best.ckpt", "08_reporting/metrics.json", "08_reporting/frame_metrics.csv",
            "08_reporting/box_plots/target.png", "08_reporting/sample.png"} <= run_artifacts(
        client, tracked_run.info.run_id)
    monkeypatch.chdir(project)  # `depth-denoise runs` in the project's folder
    capsys.readouterr()
    assert main(["runs"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and lines[1].startswith(tracked_run.info.run_id[:8])
    assert all(f"{value:.2f}" in lines[1] for value in (summary["best_val_loss"], deployed["it_ot_percent"],
                                                       metrics["unseen"]["deployed"]["it_ot_percent"]))

    # kedro run --pipeline=predict on PNG pairs as RealSense tools save them, no HQ at all, the head
    # on the whole frame (predict.mask none: the model takes no mask)
    raw = np.load(data / "01_raw" / "frames" / "00000.npz")
    lq_frames = data / "01_raw" / "lq_frames"
    lq_frames.mkdir()
    cv2.imwrite(str(lq_frames / "a_color.png"), raw["lq_rgb"][..., ::-1])
    cv2.imwrite(str(lq_frames / "a_depth.png"), np.nan_to_num(raw["lq_depth"]).astype(np.uint16))
    run(project, "predict", {"predict": {"mask": "none"}})
    assert denoised(data, raw)["mask"].all()
    png = cv2.imread(str(data / "07_model_output" / "denoised" / "a.png"), cv2.IMREAD_UNCHANGED)
    assert png.dtype == np.uint16 and png.shape == raw["lq_depth"].shape
    assert (reporting / "predict" / "a.png").stat().st_size > 0


@pytest.mark.slow(seconds=5)
def test_online_augmentation_stores_no_frames_and_trains_on_as_many_drawn_in_the_loader(small_project):
    train = {"max_epochs": 1, "loader_workers": 1, "batch_size": 2, "model": {"channels": 4},
             "online_augmentation": True}
    params = {"dataset": {"workers": 1, "augment": {"num_augmentations": 2}, "split": {"fractions": [0.5, 0.17, 0.33]}},
              "train": train}
    for pipeline in ("dataset", "train"):
        run(small_project, pipeline, params)
    augmented = FrameStore(small_project / "data" / "04_augmented" / "frames.zarr")
    assert len(augmented) == 0 and augmented.made_from["online"]  # only what the loader draws them by
    summary = json.loads((small_project / "data" / "06_models" / "model.json").read_text())
    split = json.loads((small_project / "data" / "05_model_input" / "split.json").read_text())
    assert summary["train_samples"] == 3 * len(split["train"]) and summary["test_l1_mm"] > 0
    with pytest.raises(ValueError, match=r"holds no frames \(online\), but train.online_augmentation is false"):
        run(small_project, "train", {**params, "train": {**train, "online_augmentation": False}})


@pytest.mark.slow(seconds=5)
def test_hyperparameter_search_is_resumable_and_writes_the_best(small_dataset_project):
    import yaml

    project = small_dataset_project  # 6 frames
    params = {
        **SMALL_DATASET,
        "train": {"loader_workers": 0, "batch_size": 2},
        "hpo": {"trials": 1, "max_epochs": 1, "space": {"channels": [4], "image_scale": [0.25]}},
    }
    run(project, "hpo", params)
    run(project, "hpo", params)  # the same study goes on
    best = yaml.safe_load((project / "data" / "06_models" / "best_params.yml").read_text())
    assert best["trials"] == 2 and best["val_l1_mm"] > 0
    assert best["train"]["model"]["channels"] == 4 and best["train"]["image_scale"] == 0.25
    database = project / "data" / "06_models" / "hpo.db"
    resumed = optuna.load_study(study_name="depth_denoise", storage=f"sqlite:///{database}").trials
    assert len({t.params["learning_rate"] for t in resumed}) == 2  # the second run drew a new point

    # two machines (here: two project copies, run one after the other; runs started at once share
    # a study in tests/services/test_scale_out.py) add to one study in a shared journal file
    journal = project.parent / "shared" / "hpo.log"
    copies = [project, project.parent / "machine_b"]
    shutil.copytree(project, copies[1])
    local = {**params, "hpo": {**params["hpo"], "storage": f"journal:{journal}"}}
    for copy in copies:
        (copy / "conf" / "local" / "parameters.yml").write_text(yaml.safe_dump(local))
        run(copy, "hpo")
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
    trials = optuna.load_study(study_name="depth_denoise", storage=storage).trials
    assert len(trials) == 2 and sorted(t.number for t in trials) == [0, 1]
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert len({t.params["learning_rate"] for t in trials}) == 2  # the second copy drew a new point


@pytest.mark.slow(seconds=10)
def test_the_network_can_see_a_mask_and_retraining_keeps_only_what_the_new_run_reports(small_dataset_project):
    """A model with the HQ mask's channel, then one with the LQ-only mask's, trained in the same
    project; conf/base's model without one (input_mask none) is the default pipeline's test's."""
    project = small_dataset_project
    models, lq_frames = project / "data" / "06_models", project / "data" / "01_raw" / "lq_frames"
    raw = np.load(project / "data" / "01_raw" / "frames" / "00000.npz")
    lq_frames.mkdir()  # kedro run --pipeline=predict on frames with no HQ at all
    np.savez(lq_frames / "a.npz", lq_rgb=raw["lq_rgb"], lq_depth=raw["lq_depth"])
    for input_mask in ("hq", "lq"):
        params = {
            **SMALL_DATASET,
            "train": {"max_epochs": 1, "loader_workers": 0, "batch_size": 2, "input_mask": input_mask,
                      "model": {"channels": 4}},
        }
        run(project, "train", params)
        run(project, "evaluate", params, to_outputs=["metrics"])  # no figures: the default pipeline's test draws them
        network, _ = load_network(models / "best.ckpt")
        assert network.mask_channel and network.net.inc[0].in_channels == 5
        metrics = json.loads((project / "data" / "08_reporting" / "metrics.json").read_text())
        assert metrics["deployed"]["prediction_target"]["l1"]["median"] > 0
        assert metrics["deployed"]["mask"] == "lq" and "outside_lq_mask" in metrics["deployed"]
        frame_id = metrics["test_frames"][0]
        estimates = np.load(project / "data" / "07_model_output" / "predictions" / f"{frame_id}.npz")
        frame = FrameStore(project / "data" / "03_masked" / "frames.zarr").frame(frame_id)
        assert np.isnan(estimates["prediction"][~frame.mask]).all()  # the paper's chain: inside the HQ mask only
        outside = ~frame.lq_mask & np.isfinite(frame.lq_depth)
        assert outside.any() and (estimates["deployed"][outside] == frame.lq_depth[outside]).all()  # the LQ depth
        run(project, "predict", {"predict": {"mask": "lq"}})
        assert denoised(project / "data", raw)["mask"].any()
    kept = [p.name for p in (models / "checkpoints").iterdir()]  # the second training keeps only its own files
    assert len(kept) == 1 and "-v" not in kept[0]  # no versioned name from an earlier run's file
    assert [p.name for p in (models / "logs").iterdir()] == ["version_0"]
