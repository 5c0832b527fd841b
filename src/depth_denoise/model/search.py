"""Random hyperparameter search over the paper's space (it trained 100 models), with Optuna."""

from __future__ import annotations

import copy
import logging
import tempfile
from pathlib import Path
from typing import Any

import optuna

from depth_denoise.model.training import train

logger = logging.getLogger(__name__)

SAMPLERS = ("random", "tpe")


def suggest(trial: optuna.Trial, space: dict[str, Any]) -> dict[str, Any]:
    """One point of the space: `train` overrides (`image_scale` and `model.*`)."""
    model = {
        "learning_rate": trial.suggest_float("learning_rate", *space["learning_rate"], log=True),
        "loss": trial.suggest_categorical("loss", space["loss"]),
        "bilinear": trial.suggest_categorical("bilinear", [True, False]),
        "lr_patience": trial.suggest_int("lr_patience", *space["lr_patience"]),
        "relu_output": trial.suggest_categorical("relu_output", [True, False]),
        "channels": trial.suggest_categorical("channels", space["channels"]),
        "input_skips": trial.suggest_categorical("input_skips", [True, False]),
        "valid_channel": trial.suggest_categorical("valid_channel", [True, False]),
    }
    return {"image_scale": trial.suggest_categorical("image_scale", space["image_scale"]), "model": model}


def with_overrides(params: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """`train` parameters with a trial's overrides."""
    merged = copy.deepcopy(params)
    merged["image_scale"] = overrides["image_scale"]
    merged["model"].update(overrides["model"])
    return merged


def search(augmented: Path, masked: Path, split: dict[str, list[str]], params: dict[str, Any],
           hpo: dict[str, Any], models_dir: Path) -> dict[str, Any]:
    """Run `hpo.trials` more trials of a resumable study (an RDB URL in `hpo.storage` lets many
    machines share it; default data/06_models/hpo.db), each a short training scored by its
    validation L1; returns the best trial's `train` overrides and score."""
    if hpo["sampler"] not in SAMPLERS:
        raise ValueError(f"parameter hpo.sampler must be one of {SAMPLERS}, got {hpo['sampler']!r}")
    sampler = (optuna.samplers.RandomSampler(seed=hpo["seed"]) if hpo["sampler"] == "random"
               else optuna.samplers.TPESampler(seed=hpo["seed"]))
    storage = hpo["storage"] or f"sqlite:///{models_dir / 'hpo.db'}"
    study = optuna.create_study(study_name=hpo["study_name"], storage=storage, sampler=sampler, direction="minimize",
                                load_if_exists=True)

    def objective(trial: optuna.Trial) -> float:
        overrides = suggest(trial, hpo["space"])
        trial_params = with_overrides({**params, "max_epochs": hpo["max_epochs"]}, overrides)
        with tempfile.TemporaryDirectory() as tmp:
            summary, _ = train(augmented, masked, split, trial_params, Path(tmp))
        return summary["val_l1_mm"]

    study.optimize(objective, n_trials=hpo["trials"])
    best = study.best_trial
    logger.info("Best of %d trials: #%d, validation L1 %.2f mm", len(study.trials), best.number, best.value)
    return {"val_l1_mm": best.value, "trial": best.number, "trials": len(study.trials),
            "train": suggest(optuna.trial.FixedTrial(best.params), hpo["space"])}
