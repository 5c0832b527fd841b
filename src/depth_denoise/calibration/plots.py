"""Figures of the calibration result."""

from __future__ import annotations

from matplotlib.figure import Figure

from depth_denoise.calibration.extrinsic import CalibrationResult


def residual_figure(result: CalibrationResult | None) -> Figure:
    """Per-capture box plots of the corner residuals |T p_hq - p_lq| (mm) under the extrinsic."""
    figure = Figure(figsize=(max(6.0, 0.6 * len(result.residuals_mm) + 2) if result else 6.0, 4.0))
    axes = figure.subplots()
    if result is None or not result.residuals_mm:
        axes.text(0.5, 0.5, "no calibration captures: rig.extrinsic is used", ha="center", va="center")
        axes.set_axis_off()
        return figure
    names = list(result.residuals_mm)
    axes.boxplot([result.residuals_mm[name] for name in names], showfliers=True)
    axes.set_xticks(range(1, len(names) + 1), names, rotation=45, ha="right")
    axes.set_ylabel("corner residual |T p_hq - p_lq| (mm)")
    rmse = f"{result.rmse_mm:.2f} mm" if result.rmse_mm is not None else "n/a"
    reprojection = f", reprojection {result.reprojection_rmse_px:.3f} px" if result.reprojection_rmse_px else ""
    axes.set_title(f"{result.method}: RMSE {rmse} over {result.num_frames} captures{reprojection}")
    figure.tight_layout()
    return figure
