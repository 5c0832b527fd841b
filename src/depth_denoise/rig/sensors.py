"""Depth sensor models of the simulated rig that add error terms to ray-cast depth: the additive
LQ model (`simulate.lq_model: additive`; the default `active_stereo` model, which simulates the
measurement itself, is in `active_stereo.py`) and the structured-light HQ camera.

Additive LQ (Intel RealSense D435), the first version's model, kept selectable for comparison:
its per-material offsets and multipath band are sized by assumption, not measurement. Depth
arises at the depth imager (the left IR camera, 1280x720, f ≈ 640 px) and is then forward-mapped
into the color camera's view, as the SDK's `align` does (`geometry.align_to_color`):

- disparity d = f b / z with baseline b = 50 mm; Gaussian matching noise of σ_subpixel px
  (Intel, "Tuning depth cameras for best performance": RMS error = z² σ_subpixel / (f b),
  σ_subpixel 0.05-0.1), spatially correlated over the block-matching window;
- noise growing with the incidence angle θ as θ² / (π/2 - θ)² (Nguyen, Izadi & Lovell 2012,
  "Modeling Kinect sensor noise", axial noise model);
- a low-frequency "waviness" (a smooth random disparity field; Intel's RMS figures are measured
  after a plane fit because of it);
- a material-dependent depth bias per object: light entering plastic, fruit, foam or cardboard
  scatters below the surface, so active sensors measure it behind the surface (Sarbolandi,
  Lefloch & Kolb 2015, "Kinect range sensing: structured-light versus time-of-flight Kinect");
  each YCB object has a material, each material a bias range;
- multipath in the concave corner where an object stands on the table: light reflected off the
  table adds a bias that fades with the height above the table (Fuchs 2010, "Multipath
  interference compensation in time-of-flight camera images", for the mechanism);
- block matching across depth discontinuities: foreground fattening and mixed "flying" pixels
  over the window (Scharstein & Szeliski 2002's foreground-fattening effect of window matching);
- no depth where the second imager cannot see the surface (the occlusion band on the left of
  objects, Intel's "invalid depth band") and, with a probability, where the projector's pattern
  does not reach it; dropouts at grazing angles and at random;
- disparity quantized to the D400 matcher's 1/32 px, depth to the z16 unit of 1 mm.

HQ (Zivid One+): Gaussian noise of σ 0.2 mm, no data where the projector cannot reach the
surface, dropouts at grazing angles. The σ is Zivid's "point precision" (the 1σ local noise of a
single point, as Zivid's specs terminology page defines it) of the order its One+ datasheet gives
at the working distances here; the datasheet itself could not be retrieved from this machine, so
0.2 mm stands as an assumption to check against it.

Pixel quantities (σ, windows, steps) are in the device's native pixels and scale with the
simulated resolution, so the depth statistics in mm do not depend on `resolution_scale`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.geometry import Camera, DepthStream, translation
from depth_denoise.params import Section, number
from depth_denoise.rig.scene import FIRST_OBJECT, RayHits, Scene


def _odd(size: float) -> int:
    return max(1, int(round(size)) // 2 * 2 + 1)


def _smooth_field(rng: np.random.Generator, shape: tuple[int, int], sigma_px: float) -> np.ndarray:
    """Zero-mean, unit-variance random field (H,W) float32, correlated over about `sigma_px`
    pixels: white noise blurred with a Gaussian, drawn at a coarser grid and interpolated when
    the correlation is long (the same statistics at a fraction of the cost)."""
    if sigma_px < 0.5:
        return rng.standard_normal(shape, dtype=np.float32)
    step = max(1, int(sigma_px // 4))
    coarse = rng.standard_normal((shape[0] // step + 2, shape[1] // step + 2), dtype=np.float32)
    field = cv2.GaussianBlur(coarse, (0, 0), sigma_px / step, borderType=cv2.BORDER_REFLECT)
    if step > 1:
        field = cv2.resize(field, (field.shape[1] * step, field.shape[0] * step), interpolation=cv2.INTER_LINEAR)
    field = field[: shape[0], : shape[1]]
    return (field - field.mean()) / field.std()


def _grazing(cos_incidence: np.ndarray, start_deg: float, end_deg: float, rng: np.random.Generator) -> np.ndarray:
    """Bool (H,W): dropped at grazing angles, with probability ramping from 0 at `start_deg` to 1
    at `end_deg`."""
    angle = np.degrees(np.arccos(np.clip(np.nan_to_num(cos_incidence), 0.0, 1.0)))
    chance = np.clip((angle - start_deg) / max(end_deg - start_deg, 1e-6), 0.0, 1.0)
    return rng.random(angle.shape, dtype=np.float32) < chance


@dataclass(frozen=True)
class AdditiveStereoModel(Section):
    """The additive LQ model; see the module docstring for each term's source."""

    SECTION = "simulate.additive"

    depth_imager: Camera  # native resolution
    depth_imager_offset_m: tuple[float, float, float]  # depth imager origin in the color frame
    baseline_m: float = number(above=0)  # second imager at +x of the depth imager
    projector_offset_m: tuple[float, float, float]  # projector origin in the depth imager frame
    subpixel: float = number(minimum=0)  # σ of the disparity match, native px
    window_px: int  # block-matching window, native px
    angle_gain: float = number(minimum=0)  # noise × (1 + gain θ²/(π/2 - θ)²)
    waviness_px: float = number(minimum=0)  # σ of the smooth disparity field, native px
    waviness_scale_px: float  # its correlation length, native px
    material_bias_mm: Mapping[str, tuple[float, float]]  # per material, a range to draw from
    object_materials: Mapping[str, str]  # YCB name → material; others are "default"
    multipath_mm: float  # bias on object surface at the table, fading linearly ...
    multipath_height_m: float = number(above=0)  # ... to 0 at this height above the table
    edge_threshold_px: float  # a disparity jump in the window above this is a discontinuity
    edge_fattening: float  # 0: window mean at discontinuities (flying pixels), 1: foreground
    grazing_deg: tuple[float, float]  # dropout ramps from 0 to 1 between these angles
    dropout: float = number(minimum=0)  # share of pixels lost at random
    projector_shadow_dropout: float = number(minimum=0)  # chance a pixel outside the projector's reach is lost
    disparity_step_px: float = number(above=0)  # the matcher's subpixel step
    depth_unit_mm: float = number(above=0)  # z16 depth unit

    def __post_init__(self) -> None:
        unknown = set(self.object_materials.values()) - set(self.material_bias_mm)
        if unknown or "default" not in self.material_bias_mm:
            raise InputError("parameter simulate.additive.material_bias_mm needs a 'default' range and one per "
                             f"material of object_materials (missing: {sorted(unknown) or ['default']})")


    def rms_mm(self, z_m: float) -> float:
        """Predicted depth RMS (mm) on a fronto-parallel plane at `z_m` metres, after the plane
        itself: Intel's z² σ / (f b) with the matching and waviness terms and both quantizations."""
        f, b = self.depth_imager.fx, self.baseline_m
        sigma_px = np.sqrt(self.subpixel**2 + self.waviness_px**2 + self.disparity_step_px**2 / 12)
        return float(np.hypot(1000.0 * z_m**2 * sigma_px / (f * b), self.depth_unit_mm / np.sqrt(12)))

    def depth_imagers(self, scale: float) -> list[Camera]:
        """The cameras it ray casts besides the color camera's (the depth imager, scaled)."""
        return [self.depth_imager.scaled(scale)]

    def depth_stream(self, scale: float) -> DepthStream:
        """The depth imager (scaled) and its factory pose in the color camera's frame."""
        return DepthStream(self.depth_imager.scaled(scale), translation(np.array(self.depth_imager_offset_m)))

    def render(self, scene: Scene, T_world_from_color: np.ndarray, scale: float,
               rng: np.random.Generator) -> np.ndarray:
        """Depth (h,w) float32 mm in the depth imager's view (NaN: no depth), as the D435 streams
        it before its registration to color (`depth_stream`). `scale`: the simulated resolution
        relative to native."""
        imager = self.depth_imager.scaled(scale)
        T_world_from_depth = T_world_from_color @ translation(np.array(self.depth_imager_offset_m))
        hits = scene.cast(imager, T_world_from_depth)
        second = (T_world_from_depth @ [self.baseline_m, 0.0, 0.0, 1.0])[:3]
        projector = (T_world_from_depth @ [*self.projector_offset_m, 1.0])[:3]
        seen_twice = scene.visible_from(hits.points, second)
        lit = scene.visible_from(hits.points, projector)
        hit = np.isfinite(hits.depth)

        bias = np.zeros(len(scene.placements) + FIRST_OBJECT + 1, dtype=np.float32)
        for index, placement in enumerate(scene.placements):
            material = self.object_materials.get(placement.name, "default")
            bias[FIRST_OBJECT + index] = rng.uniform(*self.material_bias_mm[material])
        on_object = hits.labels >= FIRST_OBJECT
        height = np.where(on_object, hits.points[..., 2], self.multipath_height_m)
        multipath = self.multipath_mm * np.clip(1.0 - height / self.multipath_height_m, 0.0, 1.0)
        z_mm = np.where(hit, hits.depth + bias[hits.labels] + multipath, np.inf).astype(np.float32)
        fb = np.float32(self.depth_imager.fx * self.baseline_m * 1000.0)  # native px · mm
        disparity = fb / z_mm  # native px; 0 where nothing is hit

        window = _odd(self.window_px * scale)
        theta = np.arccos(np.clip(np.nan_to_num(hits.cos_incidence), 0.0, 1.0)).clip(0.0, np.radians(89.0))
        angle_factor = 1.0 + self.angle_gain * theta**2 / (np.pi / 2 - theta) ** 2
        matching = _smooth_field(rng, imager.shape, window / 2.0)
        waviness = _smooth_field(rng, imager.shape, self.waviness_scale_px * scale)
        noise = self.subpixel * angle_factor * matching + self.waviness_px * waviness

        kernel = np.ones((window, window), np.uint8)
        near, far = cv2.dilate(disparity, kernel), cv2.erode(disparity, kernel)
        edge = (near - far) > self.edge_threshold_px
        mixed = self.edge_fattening * near + (1 - self.edge_fattening) * cv2.blur(disparity, (window, window))
        measured = np.where(edge, mixed, disparity) + noise
        measured = np.round(measured / self.disparity_step_px) * self.disparity_step_px
        with np.errstate(divide="ignore"):
            depth = np.round(fb / measured / self.depth_unit_mm) * self.depth_unit_mm

        shadowed = ~lit & (rng.random(imager.shape, dtype=np.float32) < self.projector_shadow_dropout)
        lost = _grazing(hits.cos_incidence, *self.grazing_deg, rng) | (rng.random(imager.shape) < self.dropout)
        invalid = ~hit | ~seen_twice | shadowed | lost | ~(measured > 0)
        return np.where(invalid, np.nan, depth).astype(np.float32)


@dataclass(frozen=True)
class StructuredLightModel(Section):
    """The HQ structured-light model (Zivid One+)."""

    SECTION = "simulate.hq_noise"

    sigma_mm: float = number(minimum=0)  # Gaussian depth noise
    projector_offset_m: tuple[float, float, float]  # projector origin in the HQ camera frame
    grazing_deg: tuple[float, float]
    dropout: float



    def render(self, scene: Scene, hits: RayHits, T_world_from_camera: np.ndarray,
               rng: np.random.Generator) -> np.ndarray:
        """Depth (H,W) float32 mm (NaN: no data) of the HQ camera's `hits`."""
        projector = (T_world_from_camera @ [*self.projector_offset_m, 1.0])[:3]
        lit = scene.visible_from(hits.points, projector)
        shape = hits.depth.shape
        depth = hits.depth + np.float32(self.sigma_mm) * rng.standard_normal(shape, dtype=np.float32)
        lost = _grazing(hits.cos_incidence, *self.grazing_deg, rng) | (rng.random(shape) < self.dropout)
        return np.where(np.isfinite(hits.depth) & lit & ~lost, depth, np.nan).astype(np.float32)
