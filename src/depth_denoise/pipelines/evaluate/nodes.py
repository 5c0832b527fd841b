"""Nodes of the evaluate pipeline."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from depth_denoise.deploy import Denoiser
from depth_denoise.evaluation import baselines, box_figure, error_figure, headline, sample_figure
from depth_denoise.evaluation.score import (
    GROUND_TRUTH,
    TARGET,
    TEST,
    TEST_UNSEEN,
    EvaluateParams,
    deployed_mask,
    ground_truth_views,
    measure,
    report,
    run_methods_on_frames,
)
from depth_denoise.files import NpzStream
from depth_denoise.frames import FrameStore, NpzFolder
from depth_denoise.frames.provenance import check_made_from_split, check_split_of
from depth_denoise.geometry import Camera

logger = logging.getLogger(__name__)


def run_methods(masked_frames: FrameStore, split: dict[str, list[str]], model: dict[str, Any], models_dir: Path,
            evaluate_params: dict[str, Any]) -> NpzStream:
    """The model's and each baseline's depth for every test and unseen-object frame
    (data/07_model_output)."""
    params = EvaluateParams.from_params(evaluate_params)
    check_made_from_split(model, split, str(models_dir / "model.json"), "train")
    check_split_of(split, masked_frames)
    denoiser = Denoiser.from_summary(model, models_dir)
    return run_methods_on_frames(masked_frames, _evaluated(split), denoiser,
                          baselines(masked_frames.lq_camera, params.baselines, masked_frames.lq_depth))


def _evaluated(split: dict[str, list[str]]) -> list[str]:
    """The frames the evaluation reports on: the test split, then the unseen objects'."""
    return [*split[TEST], *split.get(TEST_UNSEEN, [])]


def measure_frames(masked_frames: FrameStore, split: dict[str, list[str]], predictions: NpzFolder,
                   ground_truth: NpzFolder, recorded_rig: dict[str, Any] | None) -> pd.DataFrame:
    """Metrics per evaluated frame and method, against the HQ depth and (simulated) the ground truth."""
    recorded_lq = Camera.from_dict(recorded_rig["lq"], "rig.yml lq") if recorded_rig else None
    truth = ground_truth_views(ground_truth, _evaluated(split), recorded_lq, masked_frames.lq_camera)
    return measure(masked_frames, {TEST: split[TEST], TEST_UNSEEN: split.get(TEST_UNSEEN, [])}, predictions, truth)


def report_metrics(frame_metrics: pd.DataFrame, model: dict[str, Any],
                   evaluate_params: dict[str, Any]) -> dict[str, Any]:
    """metrics.json from the per-frame table, with bootstrap intervals; logs the headline table."""
    metrics = report(frame_metrics, model["checkpoint"], EvaluateParams.from_params(evaluate_params).bootstrap,
                     deployed_mask(model.get("hyperparameters", {})))
    logger.info("Evaluation\n%s", headline(metrics))
    return metrics


def box_plots(frame_metrics: pd.DataFrame) -> dict[str, Figure]:
    """The box plots of the test split against the HQ depth and, when measured, the ground truth."""
    test = frame_metrics[frame_metrics["section"] == TEST]
    return {reference: box_figure(test, reference) for reference in (TARGET, GROUND_TRUTH)
            if (test["reference"] == reference).any()}


def frame_figures(masked_frames: FrameStore, split: dict[str, list[str]], predictions: NpzFolder,
                  evaluate_params: dict[str, Any]) -> tuple[Figure, dict[str, Figure]]:
    """The sample figure (the test frame with the most object pixels) and error maps of the first
    few test frames."""
    params = EvaluateParams.from_params(evaluate_params)
    margin = params.crop_margin_px
    sample_id = max(split["test"], key=lambda frame_id: int(masked_frames.frame(frame_id).mask.sum()))
    sample = sample_figure(masked_frames.frame(sample_id), predictions.load(sample_id)["prediction"], sample_id, margin)
    errors = {frame_id: error_figure(masked_frames.frame(frame_id), predictions.load(frame_id), frame_id, margin)
              for frame_id in split["test"][: params.error_maps]}
    return sample, errors
