"""Extrinsic calibration of the HQ → LQ transform from ChArUco captures (paper §Calibration)."""

from depth_denoise.calibration.charuco import BoardParams, Corners, charuco_board, detect_corners
from depth_denoise.calibration.extrinsic import CalibrationParams, CalibrationResult, IcpParams, calibrate

__all__ = ["BoardParams", "CalibrationParams", "CalibrationResult", "Corners", "IcpParams", "calibrate",
           "charuco_board", "detect_corners"]
