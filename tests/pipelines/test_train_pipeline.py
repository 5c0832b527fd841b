import json

from depth_denoise.model.module import load_model
from tests.pipelines.test_dataset_pipeline import TINY, run


def test_a_short_real_training_run_writes_a_checkpoint(project):
    params = {
        "simulate": {**TINY, "num_frames": 10, "resolution_scale": 0.25},
        "dataset": {"workers": 1, "augment": {"num_augmentations": 1}},
        "train": {"max_epochs": 2, "loader_workers": 0, "batch_size": 2, "model": {"channels": 4}},
    }
    run(project, "__default__", params)
    models = project / "data" / "06_models"
    summary = json.loads((models / "model.json").read_text())
    assert summary["checkpoint"] == "best.ckpt" and summary["epochs"] == 2 and summary["train_samples"] == 16
    assert summary["test_l1_mm"] > 0 and summary["samples_per_s"] > 0
    assert load_model(models / "best.ckpt").hparams.channels == 4
    assert (models / "logs").is_dir() and (project / "data" / "08_reporting" / "loss_curve.png").stat().st_size > 0
