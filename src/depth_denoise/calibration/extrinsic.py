"""The HQ → LQ extrinsic from ChArUco captures, by two methods.

`depth_points` (the paper's): each board corner seen by both cameras is lifted to 3D with its
camera's depth and intrinsics, and one rigid transform is fitted to all frames'
correspondences (Arun/Kabsch), with RANSAC and inlier refits against outliers (the paper has
none). It inherits the LQ camera's depth noise and bias.

`board_pose` (beyond the paper): each camera's pose relative to the board from its 2D corners
and the board's known geometry, refined jointly over all frames with the transform between the
cameras (OpenCV's `stereoCalibrate`, intrinsics fixed). It does not use the noisy LQ depth.

Either can be refined by point-to-plane ICP of the two depth clouds (Open3D); the refinement is
kept only when it lowers the corner correspondences' RMSE, which ICP itself does not use.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, Literal

import cv2
import numpy as np
import open3d as o3d

from depth_denoise.calibration.charuco import BoardParams, charuco_board, detect_corners
from depth_denoise.errors import InputError
from depth_denoise.frames import RawPair
from depth_denoise.geometry import Camera, fit_rigid_robust, rigid_residuals, unproject
from depth_denoise.geometry.projection import MM_PER_M
from depth_denoise.params import Section

logger = logging.getLogger(__name__)



@dataclass(frozen=True)
class IcpParams:
    """`dataset.calibration.icp`: the optional point-to-plane ICP refinement."""

    enabled: bool
    voxel_m: float
    max_distance_m: float
    max_depth_m: float  # only the board: points farther away (the room) stay out


@dataclass(frozen=True)
class CalibrationParams(Section):
    """`dataset.calibration`: the method, the corners' depth checks, RANSAC, ICP and the board."""

    SECTION = "dataset.calibration"

    method: Literal["board_pose", "depth_points"]
    max_rmse_mm: float  # the gate: align refuses an extrinsic whose corner RMSE is above this
    min_corners: int
    depth_window_px: int
    max_depth_step_mm: float
    inlier_threshold_mm: float
    ransac_iterations: int
    seed: int
    icp: IcpParams
    board: BoardParams



@dataclass(frozen=True)
class FrameCorners:
    """One capture's corners seen by both cameras: ids (K,), pixels (K,2) in each view, and
    3D points (K,3) metres in each camera frame (NaN where the depth around a corner is unusable)."""

    frame_id: str
    ids: np.ndarray
    lq_pixels: np.ndarray
    hq_pixels: np.ndarray
    lq_points: np.ndarray
    hq_points: np.ndarray


@dataclass
class CalibrationResult:
    """The extrinsic and how well it fits (the contents of data/02_aligned/extrinsic.json)."""

    T_lq_from_hq: np.ndarray
    method: str
    rmse_mm: float | None
    num_points: int
    num_frames: int
    per_frame_rmse_mm: dict[str, float] = field(default_factory=dict)
    residuals_mm: dict[str, list[float]] = field(default_factory=dict)
    reprojection_rmse_px: float | None = None
    icp: dict[str, Any] = field(default_factory=lambda: {"enabled": False})
    skipped: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "T_lq_from_hq": self.T_lq_from_hq.tolist(),
            "method": self.method,
            "rmse_mm": self.rmse_mm,
            "num_points": self.num_points,
            "num_frames": self.num_frames,
            "per_frame_rmse_mm": self.per_frame_rmse_mm,
            "residuals_mm": self.residuals_mm,
            "reprojection_rmse_px": self.reprojection_rmse_px,
            "icp": self.icp,
            "skipped_frames": self.skipped,
        }


def corner_points(depth: np.ndarray, pixels: np.ndarray, camera: Camera, window: int,
                  max_step_mm: float) -> np.ndarray:
    """3D points (K,3) metres of corners at sub-pixel `pixels` (K,2): depth interpolated
    bilinearly; NaN where any depth in the `window` x `window` neighbourhood is missing or it
    spans more than `max_step_mm` (a depth edge)."""
    half = window // 2
    offsets = np.arange(-half, half + 1)
    cols = np.clip(np.rint(pixels[:, 0]).astype(int)[:, None, None] + offsets[None, None, :], 0, camera.width - 1)
    rows = np.clip(np.rint(pixels[:, 1]).astype(int)[:, None, None] + offsets[None, :, None], 0, camera.height - 1)
    patches = depth[rows, cols]  # (K, window, window)
    with np.errstate(invalid="ignore"):
        usable = np.isfinite(patches).all(axis=(1, 2)) & (np.ptp(patches, axis=(1, 2)) < max_step_mm)
    u0, v0 = np.floor(pixels[:, 0]).astype(int), np.floor(pixels[:, 1]).astype(int)
    du, dv = pixels[:, 0] - u0, pixels[:, 1] - v0
    u0, v0 = np.clip(u0, 0, camera.width - 2), np.clip(v0, 0, camera.height - 2)
    z = ((1 - du) * (1 - dv) * depth[v0, u0] + du * (1 - dv) * depth[v0, u0 + 1]
         + (1 - du) * dv * depth[v0 + 1, u0] + du * dv * depth[v0 + 1, u0 + 1]) / MM_PER_M
    points = camera.lift(pixels[:, 0], pixels[:, 1], z)
    points[~usable] = np.nan
    return points


def frame_corners(frame_id: str, pair: RawPair, lq: Camera, hq: Camera, detector: cv2.aruco.CharucoDetector,
                  params: CalibrationParams) -> tuple[FrameCorners | None, str]:
    """The corners of one capture seen in both views, or None and the reason it is skipped."""
    lq_corners, hq_corners = detect_corners(pair.lq_rgb, detector), detect_corners(pair.hq_rgb, detector)
    ids, lq_pixels, hq_pixels = lq_corners.common(hq_corners)
    if len(ids) < params.min_corners:
        return None, (f"{len(ids)} corners seen by both cameras (LQ {len(lq_corners.ids)}, HQ "
                      f"{len(hq_corners.ids)}), fewer than dataset.calibration.min_corners = {params.min_corners}")
    window, step = params.depth_window_px, params.max_depth_step_mm
    return FrameCorners(frame_id, ids, lq_pixels, hq_pixels,
                        corner_points(pair.lq_depth, lq_pixels, lq, window, step),
                        corner_points(pair.hq_depth, hq_pixels, hq, window, step)), ""


def _correspondences(frames: list[FrameCorners]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All frames' corners with usable depth in both views: HQ points, LQ points (N,3) metres,
    and each one's frame index (N,)."""
    hq = np.concatenate([frame.hq_points for frame in frames])
    lq = np.concatenate([frame.lq_points for frame in frames])
    index = np.concatenate([np.full(len(frame.ids), k) for k, frame in enumerate(frames)])
    usable = np.isfinite(hq).all(axis=1) & np.isfinite(lq).all(axis=1)
    return hq[usable], lq[usable], index[usable]


def fit_board_pose(frames: list[FrameCorners], board: cv2.aruco.CharucoBoard, lq: Camera,
                   hq: Camera) -> tuple[np.ndarray, float]:
    """T_lq_from_hq from the board's pose in each view, refined jointly over all frames
    (`cv2.stereoCalibrate` with the intrinsics fixed); returns it and the RMS reprojection
    error in pixels."""
    geometry = board.getChessboardCorners().astype(np.float32)
    objects = [geometry[frame.ids] for frame in frames]
    hq_pixels = [frame.hq_pixels.astype(np.float32).reshape(-1, 1, 2) for frame in frames]
    lq_pixels = [frame.lq_pixels.astype(np.float32).reshape(-1, 1, 2) for frame in frames]
    no_distortion = np.zeros(5)
    criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12)
    error, _, _, _, _, R, t, _, _ = cv2.stereoCalibrate(
        objects, hq_pixels, lq_pixels, hq.matrix, no_distortion, lq.matrix, no_distortion, (hq.width, hq.height),
        flags=cv2.CALIB_FIX_INTRINSIC, criteria=criteria)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t.reshape(3)
    return T, float(error)


def refine_icp(T: np.ndarray, pairs: list[RawPair], lq: Camera, hq: Camera, params: IcpParams) -> np.ndarray:
    """Point-to-plane ICP of the HQ depth clouds onto the LQ ones (all captures at once, points
    nearer than `max_depth_m`: the board, not the room behind it), from T."""
    def cloud(camera: Camera, key: str) -> o3d.geometry.PointCloud:
        points = np.concatenate([unproject(getattr(pair, key), camera)[0] for pair in pairs])
        points = points[points[:, 2] < params.max_depth_m]
        return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points)).voxel_down_sample(params.voxel_m)

    voxel = params.voxel_m
    source, target = cloud(hq, "hq_depth"), cloud(lq, "lq_depth")
    target.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=4 * voxel, max_nn=30))
    result = o3d.pipelines.registration.registration_icp(
        source, target, params.max_distance_m, T, o3d.pipelines.registration.TransformationEstimationPointToPlane())
    return np.asarray(result.transformation)


def calibrate(captures: Iterable[tuple[str, RawPair]], lq: Camera, hq: Camera,
              params: CalibrationParams) -> CalibrationResult:
    """The extrinsic from calibration captures by `params.method`."""
    method = params.method
    board = charuco_board(params.board)
    detector = cv2.aruco.CharucoDetector(board)
    frames, pairs, skipped = [], [], {}
    for frame_id, pair in captures:
        pair.check_cameras(lq, hq, f"calibration capture {frame_id}")
        corners, reason = frame_corners(frame_id, pair, lq, hq, detector, params)
        if corners is None:
            logger.warning("Calibration capture %s skipped: %s", frame_id, reason)
            skipped[frame_id] = reason
            continue
        frames.append(corners)
        if params.icp.enabled:
            pairs.append(pair)
    if not frames:
        if all(reason.startswith("0 corners") for reason in skipped.values()):
            raise InputError("no ChArUco corner was found in any calibration capture: check "
                             "dataset.calibration.board (squares, sizes, dictionary) against the printed board")
        raise InputError(f"no usable calibration capture ({len(skipped)} skipped): {skipped}")

    hq_points, lq_points, index = _correspondences(frames)
    threshold = params.inlier_threshold_mm / MM_PER_M
    reprojection = None
    if method == "depth_points":
        rng = np.random.default_rng(params.seed)
        T, _ = fit_rigid_robust(hq_points, lq_points, threshold, params.ransac_iterations, rng)
    else:
        T, reprojection = fit_board_pose(frames, board, lq, hq)

    icp: dict[str, Any] = {"enabled": False}
    if params.icp.enabled:
        refined = refine_icp(T, pairs, lq, hq, params.icp)
        judged = rigid_residuals(T, hq_points, lq_points) < threshold  # one set of corners for both

        def corner_rmse(transform: np.ndarray) -> float:
            distance = rigid_residuals(transform, hq_points[judged], lq_points[judged])
            return float(np.sqrt(np.mean(distance**2))) * MM_PER_M

        before, after = corner_rmse(T), corner_rmse(refined)
        icp = {"enabled": True, "accepted": after < before, "rmse_before_mm": before, "rmse_after_mm": after}
        logger.info("ICP refinement %s: corner RMSE %.2f -> %.2f mm", "kept" if after < before else "rejected",
                    before, after)
        T = refined if after < before else T

    distance = rigid_residuals(T, hq_points, lq_points) * MM_PER_M
    inliers = distance < params.inlier_threshold_mm
    per_frame = {frame.frame_id: distance[index == k] for k, frame in enumerate(frames)}
    return CalibrationResult(
        T_lq_from_hq=T,
        method=method,
        rmse_mm=float(np.sqrt(np.mean(distance[inliers if inliers.any() else slice(None)] ** 2))),
        num_points=int(inliers.sum()) if method == "depth_points" else int(sum(len(f.ids) for f in frames)),
        num_frames=len(frames),
        per_frame_rmse_mm={k: float(np.sqrt(np.mean(v**2))) for k, v in per_frame.items() if v.size},
        residuals_mm={k: np.round(v, 3).tolist() for k, v in per_frame.items()},
        reprojection_rmse_px=reprojection,
        icp=icp,
        skipped=skipped,
    )
