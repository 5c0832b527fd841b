"""Extrinsic calibration of the HQ → LQ transform from ChArUco captures (paper §Calibration)."""

from depth_denoise.calibration.charuco import Corners, charuco_board, detect_corners
from depth_denoise.calibration.extrinsic import CalibrationResult, calibrate

__all__ = ["CalibrationResult", "Corners", "calibrate", "charuco_board", "detect_corners"]
