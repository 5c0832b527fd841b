"""Training the network on the frame stores with Lightning."""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import pytorch_lightning as pl
import torch
from pytorch_lightning.callbacks import LearningRateMonitor, ModelCheckpoint
from pytorch_lightning.loggers import CSVLogger, Logger, MLFlowLogger
from pytorch_lightning.utilities import rank_zero_only

from depth_denoise.errors import InputError, StageInputError
from depth_denoise.files import atomic_file
from depth_denoise.frames import FrameStore
from depth_denoise.frames.provenance import check_made_from_split, check_split_of, split_digest
from depth_denoise.model.data import FrameDataModule
from depth_denoise.model.module import DenoiseModule
from depth_denoise.model.params import TrainParams
from depth_denoise.tracking import TrackedRun

logger = logging.getLogger(__name__)

LAUNCHED = "DEPTH_DENOISE_TRAIN_PROCESS"  # set in the processes `launch` starts: they fit


@dataclass(frozen=True)
class Training:
    """What `train` did: its summary (data/06_models/model.json) and Lightning's per-epoch log."""

    summary: dict[str, Any]
    metrics_csv: Path


def train(augmented: FrameStore, masked: FrameStore, split: dict[str, list[str]], params: TrainParams,
          models_dir: Path, tracked: TrackedRun | None = None) -> Training:
    """Fit the model, keep the best checkpoint (validation loss) as `models_dir/best.ckpt`, test it
    on the test split; the per-epoch losses and learning rate also go to the MLflow run `tracked`.
    With more than one process (`train.devices` × `train.num_nodes`) this process does not fit:
    it starts them (`launch`) and waits."""
    if params.processes > 1 and LAUNCHED not in os.environ:
        return launch(augmented, masked, split, params, models_dir, tracked)
    check_made_from_split(augmented.made_from, split, str(augmented.path), "augment")
    check_split_of(split, masked)
    if augmented.made_from.get("online", False) != params.online_augmentation:
        stored = "holds no frames (online)" if augmented.made_from.get("online") else "holds stored frames"
        online = str(params.online_augmentation).lower()
        raise StageInputError(f"{augmented.path} {stored}, but train.online_augmentation is {online} (augment with "
                              "the same parameters)", "augment")
    pl.seed_everything(params.seed, workers=True)
    data = FrameDataModule(augmented, masked, split, params)
    model = DenoiseModule(**params.model.arguments(), mask_channel=params.mask_channel,
                          detail_threshold_mm=params.detail_threshold_mm)
    for previous in (models_dir / "checkpoints", models_dir / "logs"):  # keep only what this run reports
        shutil.rmtree(previous, ignore_errors=True)
    checkpoint = ModelCheckpoint(dirpath=models_dir / "checkpoints", filename="epoch{epoch:03d}", monitor="val/loss",
                                 mode="min", save_top_k=1, auto_insert_metric_name=False)
    loggers = training_loggers(models_dir, tracked)
    gpu = torch.cuda.is_available()
    trainer = pl.Trainer(max_epochs=params.max_epochs, accelerator="auto", devices=params.devices,
                         num_nodes=params.num_nodes, strategy=params.strategy, precision=str(params.precision),
                         callbacks=[checkpoint, LearningRateMonitor("epoch")], logger=loggers, log_every_n_steps=1,
                         deterministic=not gpu,
                         enable_model_summary=False)
    start = time.perf_counter()
    trainer.fit(model, datamodule=data)
    seconds = time.perf_counter() - start
    best = models_dir / "best.ckpt"
    if trainer.is_global_zero:
        with open(checkpoint.best_model_path, "rb") as source, atomic_file(best) as file:
            shutil.copyfileobj(source, file)
    trainer.strategy.barrier()  # every process reads best.ckpt next
    validated = trainer.validate(model, datamodule=data, ckpt_path=str(best), verbose=False)[0]
    tested = trainer.test(model, datamodule=data, ckpt_path=str(best), verbose=False)[0]
    summary = {
        "checkpoint": best.name,
        "split": split_digest(split),
        "augmented_store": augmented.store_id,
        "image_scale": params.image_scale,
        "detail_threshold_mm": params.detail_threshold_mm,
        "best_val_loss": float(checkpoint.best_model_score),
        "epochs": trainer.current_epoch,
        "train_samples": len(data.train_set),
        "train_seconds": seconds,
        "samples_per_s": trainer.current_epoch * len(data.train_set) / seconds,
        "val_l1_mm": validated["val/l1_mm"],
        "test_l1_mm": tested["test/l1_mm"],
        "test_input_l1_mm": tested["test/input_l1_mm"],
        "hyperparameters": dict(model.hparams),
        **({"tracking_run": tracked.run_id} if tracked is not None and not tracked.failed else {}),
    }
    logger.info("Best checkpoint %s: val loss %.3f; test L1 %.2f mm (input %.2f mm)", best,
                summary["best_val_loss"], summary["test_l1_mm"], summary["test_input_l1_mm"])
    return Training(summary, Path(loggers[0].log_dir) / "metrics.csv")  # the CSV log


def training_loggers(models_dir: Path, tracked: TrackedRun | None) -> list[Logger]:
    """Lightning's per-epoch CSV log in `models_dir/logs`, and the MLflow run `tracked`'s logger in
    the process of global rank 0 only: another rank's would log nothing, yet import MLflow and
    open the store (seconds per process)."""
    loggers: list[Logger] = [CSVLogger(models_dir, name="logs", version=0)]
    if tracked is not None and not tracked.failed and rank_zero_only.rank == 0:
        loggers.append(MLFlowLogger(tracking_uri=tracked.store, run_id=tracked.run_id))
    return loggers


def launch(augmented: FrameStore, masked: FrameStore, split: dict[str, list[str]], params: TrainParams,
           models_dir: Path, tracked: TrackedRun | None) -> Training:
    """Train in `params.processes` processes of `depth_denoise.model.train_entry`, started by
    torchrun on this node or by srun across the nodes of a SLURM allocation, and wait for them;
    their rank 0 leaves the `Training` in `models_dir/launch/result.json`."""
    folder = models_dir / "launch"
    folder.mkdir(parents=True, exist_ok=True)
    request, result = folder / "request.json", folder / "result.json"
    result.unlink(missing_ok=True)
    with atomic_file(request) as file:
        file.write(json.dumps({"augmented": str(augmented.path), "masked": str(masked.path), "split": split,
                               "params": asdict(params), "models_dir": str(models_dir),
                               "tracked": asdict(tracked) if tracked is not None else None}).encode())
    entry = ["-m", "depth_denoise.model.train_entry", str(request)]
    if params.launcher == "torchrun":
        command = [sys.executable, "-m", "torch.distributed.run", "--standalone",
                   f"--nproc-per-node={params.devices}", *entry]
    else:
        command = ["srun", f"--nodes={params.num_nodes}", f"--ntasks-per-node={params.devices}", sys.executable, *entry]
    logger.info("Training in %d processes: %s", params.processes, " ".join(command))
    try:
        status = subprocess.run(command, env={**os.environ, LAUNCHED: "1"}).returncode
    except FileNotFoundError:
        raise InputError(f"train.launcher {params.launcher}: {command[0]} is not installed here") from None
    if status != 0 or not result.exists():
        raise RuntimeError(f"the {params.processes} training processes failed (exit code {status}): "
                           + " ".join(command))
    done = json.loads(result.read_text())
    return Training(done["summary"], Path(done["metrics_csv"]))
