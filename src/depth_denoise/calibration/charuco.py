"""ChArUco boards and their corners in images (OpenCV's aruco module)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import cv2
import numpy as np

BOARD_KEYS = ("squares_x", "squares_y", "square_m", "marker_m", "dictionary")


def charuco_board(board: Mapping[str, Any]) -> cv2.aruco.CharucoBoard:
    """The board of `dataset.calibration.board` (squares, square and marker size in m, dictionary)."""
    missing = [key for key in BOARD_KEYS if key not in board]
    if missing:
        raise ValueError(f"parameter dataset.calibration.board lacks {', '.join(missing)}")
    if not hasattr(cv2.aruco, str(board["dictionary"])):
        raise ValueError(f"parameter dataset.calibration.board.dictionary: {board['dictionary']!r} is not an "
                         "OpenCV aruco dictionary (e.g. DICT_4X4_50)")
    if not 0 < board["marker_m"] < board["square_m"]:
        raise ValueError("parameter dataset.calibration.board needs 0 < marker_m < square_m")
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, board["dictionary"]))
    return cv2.aruco.CharucoBoard((board["squares_x"], board["squares_y"]), board["square_m"], board["marker_m"],
                                  dictionary)


@dataclass(frozen=True)
class Corners:
    """Detected board corners: ids (K,) int and sub-pixel positions (K,2) float64 (u, v)."""

    ids: np.ndarray
    pixels: np.ndarray

    def common(self, other: Corners) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ids both saw, and their pixels in self and in other."""
        ids, mine, theirs = np.intersect1d(self.ids, other.ids, return_indices=True)
        return ids, self.pixels[mine], other.pixels[theirs]


def detect_corners(rgb: np.ndarray, detector: cv2.aruco.CharucoDetector) -> Corners:
    """ChArUco corners in an (H,W,3) uint8 RGB image; none found gives empty arrays."""
    pixels, ids, _, _ = detector.detectBoard(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY))
    if ids is None or len(ids) == 0:
        return Corners(ids=np.zeros(0, dtype=int), pixels=np.zeros((0, 2)))
    return Corners(ids=ids.reshape(-1).astype(int), pixels=pixels.reshape(-1, 2).astype(np.float64))
