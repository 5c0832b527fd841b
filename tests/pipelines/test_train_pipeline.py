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


def test_hyperparameter_search_is_resumable_and_writes_the_best(project):
    import yaml

    params = {
        "simulate": {**TINY, "num_frames": 10, "resolution_scale": 0.25},
        "dataset": {"workers": 1, "augment": {"num_augmentations": 0}},
        "train": {"loader_workers": 0, "batch_size": 2},
        "hpo": {"trials": 2, "max_epochs": 1, "space": {"channels": [4], "image_scale": [0.25]}},
    }
    run(project, "simulate", params)
    run(project, "dataset", params)
    run(project, "hpo", params)
    run(project, "hpo", params)  # the same study goes on
    best = yaml.safe_load((project / "data" / "06_models" / "best_params.yml").read_text())
    assert best["trials"] == 4 and best["val_l1_mm"] > 0
    assert best["train"]["model"]["channels"] == 4 and best["train"]["image_scale"] == 0.25
    assert (project / "data" / "06_models" / "hpo.db").stat().st_size > 0
