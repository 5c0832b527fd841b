"""Random hyperparameter search over the paper's space (it trained 100 models), with Optuna."""

from __future__ import annotations

import logging
import os
import socket
import tempfile
import time
import zlib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import optuna
import sqlalchemy

from depth_denoise.errors import InputError
from depth_denoise.frames import FrameStore
from depth_denoise.model.params import TrainParams
from depth_denoise.model.training import train
from depth_denoise.params import Section, number
from depth_denoise.tracking import TrackedRun

logger = logging.getLogger(__name__)



@dataclass(frozen=True)
class SearchSpace:
    """`hpo.space`: ranges ([low, high]) and choices of the searched hyperparameters."""

    learning_rate: tuple[float, float]  # log-uniform
    loss: tuple[str, ...]
    lr_patience: tuple[int, int]
    channels: tuple[int, ...]
    image_scale: tuple[float, ...]


@dataclass(frozen=True)
class HpoParams(Section):
    """`hpo`: trials per run, epochs per trial, the sampler, and the study's name and storage."""

    SECTION = "hpo"

    trials: int = number(minimum=1)
    max_epochs: int = number(minimum=1)
    sampler: Literal["random", "tpe"]
    seed: int
    study_name: str
    storage: str | None  # None: data/06_models/hpo.db; "journal:PATH": an Optuna journal file (a
                         # shared filesystem); else an RDB URL (postgresql+psycopg://...)
    space: SearchSpace



#: tries to open an RDB study storage whose tables another run is creating at the same moment
SCHEMA_ATTEMPTS = 5


def suggest(trial: optuna.Trial, space: SearchSpace) -> dict[str, Any]:
    """One point of the space: `train` overrides (`image_scale` and `model.*`)."""
    model = {
        "learning_rate": trial.suggest_float("learning_rate", *space.learning_rate, log=True),
        "loss": trial.suggest_categorical("loss", space.loss),
        "bilinear": trial.suggest_categorical("bilinear", [True, False]),
        "lr_patience": trial.suggest_int("lr_patience", *space.lr_patience),
        "relu_output": trial.suggest_categorical("relu_output", [True, False]),
        "channels": trial.suggest_categorical("channels", space.channels),
        "input_skips": trial.suggest_categorical("input_skips", [True, False]),
        "valid_channel": trial.suggest_categorical("valid_channel", [True, False]),
    }
    return {"image_scale": trial.suggest_categorical("image_scale", space.image_scale), "model": model}


def with_overrides(params: TrainParams, overrides: dict[str, Any]) -> TrainParams:
    """`train` parameters with a trial's overrides."""
    return replace(params, image_scale=overrides["image_scale"], model=replace(params.model, **overrides["model"]))


def open_storage(storage: str | None, models_dir: Path) -> optuna.storages.BaseStorage | str:
    """The study's storage: `hpo.storage` None (SQLite in `models_dir`), "journal:PATH" (a
    journal file, safe for processes on many machines sharing a filesystem) or an RDB URL
    (`postgresql+psycopg://user@host/db`: `pip install -e '.[postgres]'`), opened here so that an
    unreachable database is one line naming it (its password hidden)."""
    if storage is None:
        return f"sqlite:///{models_dir / 'hpo.db'}"
    if storage.startswith("journal:"):
        path = Path(storage.removeprefix("journal:")).expanduser()
        path.parent.mkdir(parents=True, exist_ok=True)
        return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(path)))
    failure: Exception | None = None
    for _ in range(SCHEMA_ATTEMPTS):
        try:
            return optuna.storages.RDBStorage(storage, engine_kwargs={"pool_pre_ping": True})
        except sqlalchemy.exc.IntegrityError as error:  # runs started together create its tables at once
            failure = error
            time.sleep(1.0)
        except Exception as error:  # SQLAlchemy's and the driver's errors alike: the database is out of reach
            failure = error
            break
    shown = sqlalchemy.engine.make_url(storage).render_as_string(hide_password=True) if "://" in storage else storage
    reason = str(getattr(failure, "orig", None) or failure).strip().splitlines()[0]
    raise InputError(f"parameter hpo.storage: cannot open the study's database {shown} ({reason})")


def search(augmented: FrameStore, masked: FrameStore, split: dict[str, list[str]], params: TrainParams,
           hpo: HpoParams, models_dir: Path, tracked: TrackedRun | None = None) -> dict[str, Any]:
    """Run `hpo.trials` more trials of a resumable study (`open_storage`: a journal file or an RDB
    lets runs on many machines share it), each a short training scored by its validation L1 (a
    child of the MLflow run `tracked`, with the trial's parameters, losses and score); returns
    the best trial's `train` overrides and score.

    The sampler is seeded by `hpo.seed` and the trials the study already has, so a resumed study
    draws new points; on a shared storage also by this host and process, so runs started together
    on several machines do not draw the same ones."""
    study = optuna.create_study(study_name=hpo.study_name, storage=open_storage(hpo.storage, models_dir),
                                direction="minimize", load_if_exists=True)
    entropy = [hpo.seed, len(study.trials)]
    if hpo.storage is not None:
        entropy += [zlib.crc32(socket.gethostname().encode()), os.getpid()]
    seed = int(np.random.SeedSequence(entropy).generate_state(1)[0])
    study.sampler = (optuna.samplers.RandomSampler(seed=seed) if hpo.sampler == "random"
                     else optuna.samplers.TPESampler(seed=seed))

    def objective(trial: optuna.Trial) -> float:
        trial_params = with_overrides(replace(params, max_epochs=hpo.max_epochs), suggest(trial, hpo.space))
        child = tracked.child(f"trial {trial.number}") if tracked is not None else None
        if child is not None:
            child.log_params({"trial": trial.number, **{f"trial.{key}": value for key, value in trial.params.items()}})
        with tempfile.TemporaryDirectory() as tmp:
            score = train(augmented, masked, split, trial_params, Path(tmp), child).summary["val_l1_mm"]
        if child is not None:
            child.log_metrics({"val_l1_mm": score})
            child.finish()
        return score

    study.optimize(objective, n_trials=hpo.trials)
    best = study.best_trial
    logger.info("Best of %d trials: #%d, validation L1 %.2f mm", len(study.trials), best.number, best.value)
    return {"val_l1_mm": best.value, "trial": best.number, "trials": len(study.trials),
            "train": suggest(optuna.trial.FixedTrial(best.params), hpo.space)}
