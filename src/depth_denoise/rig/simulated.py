"""A simulated LQ/HQ rig: example frame pairs of YCB table-top scenes with simple sensor noise.

This renders geometrically exact pairs (both cameras see the same scene through the true
extrinsic) with per-pixel Gaussian depth noise: LQ as active stereo (RMS = z² σ_subpixel /
(f baseline), Intel's "Tuning depth cameras for best performance"), quantized to 1 mm, with
random dropouts; HQ sub-millimetre. It is the demo's and the tests' data source.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from depth_denoise.frames import RawPair
from depth_denoise.geometry import Camera, validate_extrinsic
from depth_denoise.rig.scene import Placement, Scene, shade, ycb_mesh, ycb_radius


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """4x4 world-from-camera pose at `eye` looking at `target` (camera x right, y down, z ahead;
    world z up)."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([right, down, forward])
    pose[:3, 3] = eye
    return pose


@dataclass(frozen=True)
class SimulatedRig:
    """The simulate parameters, resolved; `render(index)` gives frame `index` of the run."""

    lq: Camera
    hq: Camera
    T_lq_from_hq: np.ndarray
    params: Mapping[str, Any]

    @classmethod
    def from_params(cls, simulate: Mapping[str, Any], rig: Mapping[str, Any]) -> SimulatedRig:
        """Cameras from `rig` scaled by `simulate.resolution_scale`; checks every parameter."""
        scale = simulate["resolution_scale"]
        if not isinstance(scale, (int, float)) or not scale > 0:
            raise ValueError(f"parameter simulate.resolution_scale must be positive, got {scale!r}")
        if simulate["num_frames"] < 1:
            raise ValueError(f"parameter simulate.num_frames must be at least 1, got {simulate['num_frames']}")
        low, high = simulate["objects_per_scene"]
        if not 1 <= low <= high:
            raise ValueError(f"parameter simulate.objects_per_scene must be [min, max] with 1 <= min <= max, "
                             f"got {simulate['objects_per_scene']}")
        for name in simulate["objects"]:
            ycb_mesh(name)
        lq = Camera.from_dict(rig["lq"], "rig.lq").scaled(scale)
        hq = Camera.from_dict(rig["hq"], "rig.hq").scaled(scale)
        return cls(lq, hq, validate_extrinsic(rig["extrinsic"], "parameter rig.extrinsic"), dict(simulate))

    def recorded_rig(self) -> dict[str, Any]:
        """What goes to `data/01_raw/rig.yml`: the cameras as simulated."""
        return {"lq": self.lq.to_dict(), "hq": self.hq.to_dict()}

    def _placements(self, rng: np.random.Generator) -> list[Placement]:
        p = self.params
        count = int(rng.integers(p["objects_per_scene"][0], p["objects_per_scene"][1] + 1))
        names = rng.choice(p["objects"], size=count, replace=False)
        placed: list[Placement] = []
        for name in sorted(names, key=ycb_radius, reverse=True):  # the largest is hardest to fit
            for _ in range(p["placement_tries"]):
                x, y = rng.uniform(-p["placement_radius_m"], p["placement_radius_m"], 2)
                clear = all(np.hypot(x - q.x, y - q.y) > ycb_radius(name) + ycb_radius(q.name) for q in placed)
                if clear:
                    placed.append(Placement(str(name), float(x), float(y), float(rng.uniform(0, 2 * np.pi))))
                    break
            else:
                raise ValueError(f"could not place {name} without overlap in {p['placement_tries']} tries: "
                                 "raise simulate.placement_radius_m or lower simulate.objects_per_scene")
        return placed

    @property
    def frame_ids(self) -> list[str]:
        """Ids of the frames `render(0)`, `render(1)`, ...: zero-padded indices."""
        return [f"{index:05d}" for index in range(self.params["num_frames"])]

    def render(self, index: int) -> RawPair:
        """Frame `index`; seeded by (simulate.seed, index), so the same
        parameters give the same bytes whatever the number of workers."""
        p = self.params
        rng = np.random.default_rng([p["seed"], index])
        placements = self._placements(rng)
        distance = rng.uniform(*p["distance_m"])
        tilt = np.radians(rng.uniform(*p["tilt_deg"]))
        azimuth = rng.uniform(-np.pi, np.pi) * p["azimuth_range"]
        eye = distance * np.array([np.sin(azimuth) * np.cos(tilt), -np.cos(azimuth) * np.cos(tilt), np.sin(tilt)])
        rig_pose = look_at(eye, np.zeros(3))
        midpoint = np.eye(4)
        midpoint[:3, 3] = -self.T_lq_from_hq[:3, 3] / 2  # aim the point between the two cameras
        lq_pose = rig_pose @ midpoint
        hq_pose = lq_pose @ self.T_lq_from_hq
        wall_y = float(rng.uniform(*p["wall_distance_m"]))
        scene = Scene(placements, wall_y)
        views = {}
        for name, camera, pose in (("lq", self.lq, lq_pose), ("hq", self.hq, hq_pose)):
            hits = scene.cast(camera, pose)
            views[name] = (shade(hits, placements, eye, p["texture_frequency"]), hits.depth)
        lq_rgb, lq_depth = views["lq"]
        hq_rgb, hq_depth = views["hq"]
        return RawPair(lq_rgb=lq_rgb, lq_depth=self._lq_noise(lq_depth, rng), hq_rgb=hq_rgb,
                       hq_depth=self._hq_noise(hq_depth, rng))

    def _lq_noise(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Active-stereo depth noise: RMS z² σ_subpixel / (f baseline), 1 mm steps, dropouts."""
        noise = self.params["lq_noise"]
        z_m = depth / 1000.0
        rms_mm = 1000.0 * z_m**2 * noise["subpixel"] / (noise["focal_px"] * noise["baseline_m"])
        noisy = np.round(depth + rms_mm * rng.standard_normal(depth.shape)).astype(np.float32)
        noisy[rng.random(depth.shape) < noise["dropout"]] = np.nan
        return noisy

    def _hq_noise(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Structured-light noise: Gaussian with `hq_noise.sigma_mm`."""
        sigma = self.params["hq_noise"]["sigma_mm"]
        return (depth + sigma * rng.standard_normal(depth.shape)).astype(np.float32)
