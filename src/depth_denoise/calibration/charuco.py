"""ChArUco boards and their corners in images (OpenCV's aruco module)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.params import Section


@dataclass(frozen=True)
class BoardParams(Section):
    """`dataset.calibration.board`: the ChArUco board (squares, square and marker size in m, the
    aruco dictionary's name)."""

    SECTION = "dataset.calibration.board"

    squares_x: int
    squares_y: int
    square_m: float
    marker_m: float
    dictionary: str

    def __post_init__(self) -> None:
        if not hasattr(cv2.aruco, str(self.dictionary)):
            raise InputError(f"parameter dataset.calibration.board.dictionary: {self.dictionary!r} is not an "
                             "OpenCV aruco dictionary (e.g. DICT_4X4_50)")
        if not 0 < self.marker_m < self.square_m:
            raise InputError("parameter dataset.calibration.board needs 0 < marker_m < square_m")


    @property
    def size_m(self) -> tuple[float, float]:
        """The board's (width, height) in metres."""
        return self.squares_x * self.square_m, self.squares_y * self.square_m


def charuco_board(board: BoardParams) -> cv2.aruco.CharucoBoard:
    """OpenCV's board of `dataset.calibration.board`."""
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, board.dictionary))
    return cv2.aruco.CharucoBoard((board.squares_x, board.squares_y), board.square_m, board.marker_m, dictionary)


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
