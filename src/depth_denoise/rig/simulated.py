"""The simulated LQ/HQ rig: the default data source, and the ground truth a real rig never gives.

A scene is a textured table, a wall 1.5-2 m away and 1-4 YCB objects resting on the table
(upright or on a side), seen by the rig from 0.5-1 m, looking down at 40-60°. The LQ camera
(RealSense D435, depth aligned to color) and the HQ camera (Zivid One+) are mounted side by side
with the true extrinsic `T_lq_from_hq`; each renders through its sensor model (`sensors.py`).
Every frame is seeded by (simulate.seed, stream, index), so the same parameters give the same
bytes whatever the number of workers, and ground truth renders the very scene of its frame.
"""

from __future__ import annotations

from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal, get_args

import cv2
import numpy as np

from depth_denoise.calibration.charuco import BoardParams, charuco_board
from depth_denoise.errors import InputError
from depth_denoise.frames import RawPair
from depth_denoise.frames.raw import UNSEEN_PREFIX
from depth_denoise.geometry import Camera, DepthStream, axis_rotation, facing_wall, look_at, validate_extrinsic
from depth_denoise.params import Section, number
from depth_denoise.rig.active_stereo import ActiveStereoModel
from depth_denoise.rig.scene import FIRST_OBJECT, Board, Placement, RayHits, Scene, shade, ycb_mesh
from depth_denoise.rig.sensors import AdditiveStereoModel, StructuredLightModel

BYTES_PER_PIXEL = 250  # peak memory of one frame's rendering per image pixel (1.32 GB / 5.3 Mpx at full size)
STREAM_SCENE, STREAM_NOISE, STREAM_CALIBRATION, STREAM_WALL = 0, 1, 2, 3  # random streams of a frame
STREAM_UNSEEN_SCENE, STREAM_UNSEEN_NOISE = 4, 5  # and of an unseen-object frame

LqModel = Literal["active_stereo", "additive"]  # the D435 models: simulate.lq_model
LQ_MODELS = get_args(LqModel)


@dataclass(frozen=True)
class RigPose:
    """The rig's pose for one frame: LQ and HQ camera poses (4x4 world-from-camera), the rig's
    eye (the light comes from its direction) and the aimed table point."""

    lq: np.ndarray
    hq: np.ndarray
    eye: np.ndarray
    target: np.ndarray


def available_memory_bytes() -> int | None:
    """MemAvailable of /proc/meminfo in bytes (None where there is none)."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


@dataclass(frozen=True)
class BoardPoseParams:
    """`simulate.calibration`: how the ChArUco board is held in front of the rig."""

    distance_m: tuple[float, float]
    tilt_deg: float  # about the board's x and y axes, each up to this far
    roll_deg: float
    texture_px_per_m: float
    supersampling: int  # color rendered at k x and area-averaged: sharp, sub-pixel-true corners


@dataclass(frozen=True)
class SimulateParams(Section):
    """`simulate` (conf/base/parameters_simulate.yml, each key commented there)."""

    SECTION = "simulate"

    num_frames: int = number(minimum=1)
    num_calibration_frames: int = number(minimum=0)
    seed: int
    resolution_scale: float = number(above=0)
    workers: int | None
    true_extrinsic: list[list[float]] | None
    objects: tuple[str, ...]
    objects_per_scene: tuple[int, int]
    on_side_probability: float
    placement_radius_m: float = number(above=0)
    placement_tries: int
    position_tries: int
    view_margin: float
    distance_m: tuple[float, float]
    tilt_deg: tuple[float, float]
    azimuth_deg: float
    wall_distance_m: tuple[float, float]
    texture_frequency: float = number(above=0)
    calibration: BoardPoseParams
    lq_model: LqModel
    active_stereo: ActiveStereoModel
    additive: AdditiveStereoModel
    hq_noise: StructuredLightModel
    unseen_objects: tuple[str, ...] = ()  # held out: only in the num_unseen_frames scenes of their own
    num_unseen_frames: int = number(0, minimum=0)
    overwrite: bool = False  # replace data/01_raw folders that hold captured or imported frames
    cluster: str | None = None  # render on a Dask cluster: "local" or a scheduler address

    def __post_init__(self) -> None:
        low, high = self.objects_per_scene
        if not 1 <= low <= high <= len(self.objects):
            raise InputError("parameter simulate.objects_per_scene must be [min, max] with 1 <= min <= max <= "
                             f"the number of simulate.objects, got {list(self.objects_per_scene)}")
        shared = sorted(set(self.objects) & set(self.unseen_objects))
        if shared:
            raise InputError(f"parameter simulate.unseen_objects must not be in simulate.objects: {', '.join(shared)}")
        if self.num_unseen_frames and not self.unseen_objects:
            raise InputError("parameter simulate.num_unseen_frames needs simulate.unseen_objects")
        for name in (*self.objects, *self.unseen_objects):
            ycb_mesh(name)



@dataclass(frozen=True)
class SimulatedRig:
    """The simulated rig: its cameras at the simulated resolution, the true extrinsic, the
    `simulate` parameters and the calibration board."""

    lq: Camera
    hq: Camera
    T_lq_from_hq: np.ndarray
    params: SimulateParams
    board: BoardParams | None

    @classmethod
    def from_params(cls, simulate: Mapping[str, Any], rig: Mapping[str, Any],
                    board: Mapping[str, Any] | None = None) -> SimulatedRig:
        """Cameras from `rig` scaled by `simulate.resolution_scale`; raises naming a bad parameter."""
        params = SimulateParams.from_params(simulate)
        lq = Camera.from_dict(rig["lq"], "rig.lq").scaled(params.resolution_scale)
        hq = Camera.from_dict(rig["hq"], "rig.hq").scaled(params.resolution_scale)
        if params.true_extrinsic is not None:
            T = validate_extrinsic(params.true_extrinsic, "parameter simulate.true_extrinsic")
        else:
            T = validate_extrinsic(rig["extrinsic"], "parameter rig.extrinsic")
        return cls(lq, hq, T, params, None if board is None else BoardParams.from_params(board))

    def check_memory(self, workers: int) -> None:
        """Raise when `workers` frames rendered at once would not fit in the memory available
        now: each takes about `BYTES_PER_PIXEL` per pixel of its LQ, HQ and depth-imager images
        (1.3 GB at full size, measured by bench/simulate.py)."""
        imagers = self.stereo.depth_imagers(self.params.resolution_scale)
        pixels = sum(camera.width * camera.height for camera in (self.lq, self.hq, *imagers))
        needed, available = workers * pixels * BYTES_PER_PIXEL, available_memory_bytes()
        if available is not None and needed > available:
            raise InputError(f"parameter simulate.resolution_scale = {self.params.resolution_scale} with {workers} "
                             f"worker(s) needs about {needed / 1e9:.1f} GB, but {available / 1e9:.1f} GB are "
                             "available: lower simulate.resolution_scale or simulate.workers")

    @property
    def stereo(self) -> ActiveStereoModel | AdditiveStereoModel:
        """The LQ (D435) sensor model `simulate.lq_model` names."""
        return self.params.active_stereo if self.params.lq_model == "active_stereo" else self.params.additive

    @property
    def structured_light(self) -> StructuredLightModel:
        """The HQ (Zivid) sensor model."""
        return self.params.hq_noise

    # --- frame ids -------------------------------------------------------------------------

    @property
    def frame_ids(self) -> list[str]:
        """Ids of frames 0, 1, ...: zero-padded indices, then `unseen_<n>` for the scenes of the
        held-out objects."""
        return ([f"{index:05d}" for index in range(self.params.num_frames)]
                + [f"{UNSEEN_PREFIX}{n:03d}" for n in range(self.params.num_unseen_frames)])

    def _kind(self, index: int) -> tuple[int, int, int, tuple[str, ...]]:
        """Frame `index`'s scene stream, noise stream, index within its kind and its objects."""
        if index < self.params.num_frames:
            return STREAM_SCENE, STREAM_NOISE, index, self.params.objects
        return STREAM_UNSEEN_SCENE, STREAM_UNSEEN_NOISE, index - self.params.num_frames, self.params.unseen_objects

    @property
    def calibration_ids(self) -> list[str]:
        return [f"calib_{index:03d}" for index in range(self.params.num_calibration_frames)]

    @property
    def depth_stream(self) -> DepthStream:
        """The LQ camera's depth stream before its registration to color (factory calibration)."""
        return self.stereo.depth_stream(self.params.resolution_scale)

    def recorded_rig(self) -> dict[str, Any]:
        """What goes to `data/01_raw/rig.yml`: the cameras as simulated, and the LQ depth stream."""
        return {"lq": self.lq.to_dict(), "hq": self.hq.to_dict(), "lq_depth": self.depth_stream.to_dict()}

    # --- scenes ----------------------------------------------------------------------------

    def _view(self, rng: np.random.Generator) -> RigPose:
        params = self.params
        distance = rng.uniform(*params.distance_m)
        tilt = np.radians(rng.uniform(*params.tilt_deg))
        azimuth = np.radians(rng.uniform(-1.0, 1.0) * params.azimuth_deg)
        eye = distance * np.array([np.sin(azimuth) * np.cos(tilt), -np.cos(azimuth) * np.cos(tilt), np.sin(tilt)])
        target = np.zeros(3)
        rig_pose = look_at(eye, target)
        # the rig aims the point between its two cameras at the target
        lq = rig_pose @ np.linalg.inv(self._midpoint())
        return RigPose(lq=lq, hq=lq @ self.T_lq_from_hq, eye=eye, target=target)

    def _midpoint(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, 3] = self.T_lq_from_hq[:3, 3] / 2
        return T

    def _in_both_views(self, point: np.ndarray, view: RigPose, margin: float) -> bool:
        for camera, pose in ((self.lq, view.lq), (self.hq, view.hq)):
            local = np.linalg.inv(pose)[:3] @ np.append(point, 1.0)
            u, v = camera.project(local)
            if not (local[2] > 0 and margin * camera.width <= u <= (1 - margin) * camera.width
                    and margin * camera.height <= v <= (1 - margin) * camera.height):
                return False
        return True

    def _placements(self, rng: np.random.Generator, view: RigPose, objects: tuple[str, ...]) -> list[Placement]:
        """1-4 objects resting without overlap inside both views; a draw that does not fit is
        drawn again (a close rig sees little table), up to `simulate.placement_tries` times."""
        params = self.params
        for _ in range(params.placement_tries):
            placed = self._try_placements(rng, view, objects)
            if placed is not None:
                return placed
        raise InputError(f"could not place objects without overlap inside both views in {params.placement_tries} "
                         "tries: raise simulate.placement_radius_m or lower simulate.objects_per_scene")

    def _try_placements(self, rng: np.random.Generator, view: RigPose,
                        objects: tuple[str, ...]) -> list[Placement] | None:
        params = self.params
        low, high = params.objects_per_scene
        count = int(rng.integers(min(low, len(objects)), min(high, len(objects)) + 1))
        candidates = []
        for name in rng.choice(objects, size=count, replace=False):
            on_side = rng.random() < params.on_side_probability
            candidates.append(Placement(str(name), 0.0, 0.0, 0.0, int(rng.integers(1, 3)) if on_side else 0))
        placed: list[Placement] = []
        for candidate in sorted(candidates, key=lambda c: -c.radius):  # the largest is hardest to fit
            for _ in range(params.position_tries):
                x, y = view.target[:2] + rng.uniform(-params.placement_radius_m, params.placement_radius_m, 2)
                clear = all(np.hypot(x - q.x, y - q.y) > candidate.radius + q.radius for q in placed)
                if clear and self._in_both_views(np.array([x, y, 0.03]), view, params.view_margin):
                    placed.append(replace(candidate, x=float(x), y=float(y), yaw=float(rng.uniform(0, 2 * np.pi))))
                    break
            else:
                return None
        return placed

    def scene(self, index: int) -> tuple[Scene, RigPose]:
        """The scene and rig pose of frame `index`."""
        stream, _, local, objects = self._kind(index)
        rng = np.random.default_rng([self.params.seed, stream, local])
        view = self._view(rng)
        wall_y = float(rng.uniform(*self.params.wall_distance_m))
        return Scene(self._placements(rng, view, objects), wall_y, self.params.texture_frequency), view

    # --- rendering -------------------------------------------------------------------------

    def _color(self, scene: Scene, view: RigPose, camera: Camera, pose: np.ndarray, hits: RayHits,
               supersampling: int) -> np.ndarray:
        """The camera's RGB image; with supersampling k > 1 rendered at k times the resolution and
        area-averaged, as a sensor integrates over its pixels (sharp edges for sub-pixel work)."""
        light = view.eye - view.target
        if supersampling <= 1:
            return shade(hits, scene, light)
        fine = shade(scene.cast(camera.scaled(supersampling), pose), scene, light)
        return cv2.resize(fine, (camera.width, camera.height), interpolation=cv2.INTER_AREA)

    def _lq_view(self, scene: Scene, view: RigPose, rng: np.random.Generator,
                 supersampling: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB, the depth registered to color and the depth stream's own (native) depth."""
        hits = scene.cast(self.lq, view.lq)
        rgb = self._color(scene, view, self.lq, view.lq, hits, supersampling)
        native = self.stereo.render(scene, view.lq, self.params.resolution_scale, rng)
        return rgb, self.depth_stream.registered(native, self.lq), native

    def _hq_view(self, scene: Scene, view: RigPose, rng: np.random.Generator,
                 supersampling: int) -> tuple[np.ndarray, np.ndarray]:
        hits = scene.cast(self.hq, view.hq)
        rgb = self._color(scene, view, self.hq, view.hq, hits, supersampling)
        return rgb, self.structured_light.render(scene, hits, view.hq, rng)

    def _render_pair(self, scene: Scene, view: RigPose, key: list[int], supersampling: int = 1) -> RawPair:
        """Both cameras' views, rendered in two threads (numpy and Open3D release the GIL), each
        with its own random stream `key + [camera]`, so the bytes do not depend on timing."""
        with ThreadPoolExecutor(max_workers=2) as pool:
            lq = pool.submit(self._lq_view, scene, view, np.random.default_rng([*key, 0]), supersampling)
            hq = pool.submit(self._hq_view, scene, view, np.random.default_rng([*key, 1]), supersampling)
            (lq_rgb, lq_depth, native), (hq_rgb, hq_depth) = lq.result(), hq.result()
        return RawPair(lq_rgb=lq_rgb, lq_depth=lq_depth, hq_rgb=hq_rgb, hq_depth=hq_depth, lq_depth_native=native)

    def render(self, index: int) -> RawPair:
        """Raw pair of frame `index`."""
        scene, view = self.scene(index)
        _, stream, local, _ = self._kind(index)
        return self._render_pair(scene, view, [self.params.seed, stream, local])

    def ground_truth(self, index: int) -> dict[str, np.ndarray]:
        """Frame `index`'s truth in the LQ view: noise-free `lq_depth` (mm, NaN: nothing), object
        `mask`, per-pixel `object_ids` (0: none, k: the k-th object of `object_names`)."""
        scene, view = self.scene(index)
        hits = scene.cast(self.lq, view.lq)
        objects = hits.labels >= FIRST_OBJECT
        return {
            "lq_depth": np.where(np.isfinite(hits.depth), hits.depth, np.nan).astype(np.float32),
            "mask": objects,
            "object_ids": np.where(objects, hits.labels - FIRST_OBJECT + 1, 0).astype(np.int16),
            "object_names": np.array([placement.name for placement in scene.placements]),
        }

    def render_calibration(self, index: int) -> RawPair:
        """Calibration capture `index`: the ChArUco board of `dataset.calibration.board` held in
        front of the rig at a varied pose, seen by both cameras through their noise models."""
        params, board = self.params.calibration, self.board
        rng = np.random.default_rng([self.params.seed, STREAM_CALIBRATION, index])
        view = self._view(rng)
        rig_pose = view.lq @ self._midpoint()
        distance = rng.uniform(*params.distance_m)
        R = rig_pose[:3, :3] @ axis_rotation(0, np.radians(rng.uniform(-1, 1) * params.tilt_deg)) \
            @ axis_rotation(1, np.radians(rng.uniform(-1, 1) * params.tilt_deg)) \
            @ axis_rotation(2, np.radians(rng.uniform(-1, 1) * params.roll_deg))
        pose = np.eye(4)
        pose[:3, :3] = R
        pose[:3, 3] = rig_pose[:3, 3] + distance * rig_pose[:3, 2]
        size = board.size_m
        pixels_per_m = params.texture_px_per_m
        image = charuco_board(board).generateImage((round(size[0] * pixels_per_m), round(size[1] * pixels_per_m)))
        wall_y = float(rng.uniform(*self.params.wall_distance_m))
        scene = Scene([], wall_y, self.params.texture_frequency, Board(pose=pose, size=size, image=image), table=False)
        return self._render_pair(scene, view, [self.params.seed, STREAM_CALIBRATION, index], params.supersampling)

    def render_wall(self, distance_m: float, index: int = 0,
                    yaw_deg: float = 0.0) -> tuple[RawPair, np.ndarray, np.ndarray]:
        """The rig facing a flat wall `distance_m` away along its axis, turned `yaw_deg` from
        square (a real wall is never quite square to the camera), as Intel measures depth RMS:
        the raw pair and the true LQ and HQ depth (mm) of that wall."""
        eye, target = facing_wall(distance_m, yaw_deg)
        lq = look_at(eye, target) @ np.linalg.inv(self._midpoint())
        view = RigPose(lq=lq, hq=lq @ self.T_lq_from_hq, eye=eye, target=target)
        scene = Scene([], distance_m, self.params.texture_frequency, table=False)
        pair = self._render_pair(scene, view, [self.params.seed, STREAM_WALL, index])
        return pair, scene.cast(self.lq, view.lq).depth, scene.cast(self.hq, view.hq).depth
