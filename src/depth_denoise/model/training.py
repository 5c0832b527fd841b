"""Training the network on the frame stores with Lightning."""

from __future__ import annotations

import logging
import shutil
import time
from pathlib import Path
from typing import Any

import pandas as pd
import pytorch_lightning as pl
import torch
from matplotlib.figure import Figure
from pytorch_lightning.callbacks import ModelCheckpoint
from pytorch_lightning.loggers import CSVLogger

from depth_denoise.files import atomic_file
from depth_denoise.model.data import FrameDataModule
from depth_denoise.model.module import DenoiseModule

logger = logging.getLogger(__name__)


def data_params(params: dict[str, Any]) -> dict[str, Any]:
    """What the data module needs of `train`: loading and the input's form."""
    return {key: params[key] for key in ("image_scale", "batch_size", "loader_workers")} | {
        key: params["model"][key] for key in ("depth_scale_mm", "valid_channel")}


def loss_figure(metrics_csv: Path) -> Figure:
    """Training and validation loss per epoch from Lightning's CSV log."""
    metrics = pd.read_csv(metrics_csv)
    figure = Figure(figsize=(7, 4))
    axes = figure.subplots()
    for column, label in (("train/loss_epoch", "train"), ("val/loss", "validation")):
        if column in metrics:
            series = metrics[["epoch", column]].dropna()
            axes.plot(series["epoch"], series[column], marker="o", label=label)
    axes.set(xlabel="epoch", ylabel="masked loss (mm)", title="training")
    axes.legend()
    figure.tight_layout()
    return figure


def train(augmented: Path, masked: Path, split: dict[str, list[str]], params: dict[str, Any],
          models_dir: Path) -> tuple[dict[str, Any], Figure]:
    """Fit the model, keep the best checkpoint (validation loss) as `models_dir/best.ckpt`, test it
    on the test split; returns a summary and the loss-curve figure."""
    pl.seed_everything(params["seed"], workers=True)
    data = FrameDataModule(augmented, masked, split, data_params(params))
    model = DenoiseModule(**params["model"])
    checkpoint = ModelCheckpoint(dirpath=models_dir, filename="epoch{epoch:03d}", monitor="val/loss", mode="min",
                                 save_top_k=1, auto_insert_metric_name=False)
    csv = CSVLogger(models_dir, name="logs")
    gpu = torch.cuda.is_available()
    trainer = pl.Trainer(max_epochs=params["max_epochs"], accelerator="auto", devices=1,
                         precision="16-mixed" if gpu else "32-true", callbacks=[checkpoint], logger=csv,
                         log_every_n_steps=1, deterministic=not gpu, enable_model_summary=False)
    start = time.perf_counter()
    trainer.fit(model, datamodule=data)
    seconds = time.perf_counter() - start
    best = models_dir / "best.ckpt"
    with open(checkpoint.best_model_path, "rb") as source, atomic_file(best) as file:
        shutil.copyfileobj(source, file)
    validated = trainer.validate(model, datamodule=data, ckpt_path=str(best), verbose=False)[0]
    tested = trainer.test(model, datamodule=data, ckpt_path=str(best), verbose=False)[0]
    summary = {
        "checkpoint": best.name,
        "image_scale": params["image_scale"],
        "best_val_loss": float(checkpoint.best_model_score),
        "epochs": trainer.current_epoch,
        "train_samples": len(data.train_set),
        "train_seconds": seconds,
        "samples_per_s": trainer.current_epoch * len(data.train_set) / seconds,
        "val_l1_mm": validated["val/l1_mm"],
        "test_l1_mm": tested["test/l1_mm"],
        "test_input_l1_mm": tested["test/input_l1_mm"],
        "hyperparameters": dict(model.hparams),
    }
    logger.info("Best checkpoint %s: val loss %.3f; test L1 %.2f mm (input %.2f mm)", best,
                summary["best_val_loss"], summary["test_l1_mm"], summary["test_input_l1_mm"])
    return summary, loss_figure(Path(csv.log_dir) / "metrics.csv")
