"""Evaluation: the paper's metrics, the baselines a user would try, and the figures."""

from depth_denoise.evaluation.baselines import RealSenseChain, baselines, bilateral
from depth_denoise.evaluation.metrics import METRICS, frame_metrics, it_ot_percent, summarize
from depth_denoise.evaluation.plots import box_figure, error_figure, sample_figure
from depth_denoise.evaluation.score import headline, measure, report, run_methods_on_frames

__all__ = ["METRICS", "RealSenseChain", "baselines", "bilateral", "box_figure", "error_figure", "frame_metrics",
           "headline", "it_ot_percent", "measure", "run_methods_on_frames", "report", "sample_figure", "summarize"]
