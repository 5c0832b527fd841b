"""The D435 simulated as the active-stereo camera it is: a dot projector, two IR imagers and a
semi-global matcher, so its errors come out of the measuring process instead of added terms.

Per frame:

1. the scene is ray cast from the left and right IR imagers and tested for visibility from the
   projector between them; the right imager is posed and aimed as the unit really is
   (`UnitCalibration`: a baseline, a principal point and a row that differ from what its factory
   calibration says), while the matcher assumes the nominal, rectified pair `baseline_m` apart;
2. each imager's IR image: the projector's static pseudo-random dot pattern (its dots, field and
   position: `Projector`) lands on the surfaces it reaches, falling off with the squared distance
   and the incidence cosine, plus ambient IR; the surface reflects it diffusely by its material's
   IR reflectance times the label's luminance, and a glossy material mirrors part of it into a
   Blinn-Phong lobe around the direction to each imager, so the two imagers see its highlights at
   different places; a translucent material shows the dots deeper along each imager's ray
   (subsurface scattering) and spread; auto exposure, shot and read noise and a 10-bit ADC make
   the pixel values;
3. OpenCV's `StereoSGBM` matches the pair (semi-global aggregation, a left-right check, a
   uniqueness ratio and a speckle filter), a texture threshold drops matches on blank patches as
   the D4's does, a sub-pixel estimator with the shipped default's pull towards whole pixels
   refines it to 1/32 px, and depth = f b / d in z16 units with the nominal f b;
4. the depth is forward-mapped into the color camera as the SDK's `align` does
   (`geometry.align_to_color`), through the factory depth-to-color extrinsic while the unit's
   true one differs by its calibration error.

Noise growing with z², an absolute bias growing with z², fattened edges and flying pixels, the
shadows of the projector and of the second imager, the invalid band on the left, holes behind
edges in the color view, failures at grazing angles, on dark and on shiny surfaces all emerge
from these steps; no error term is added to the depth. Sources and
assumptions of the parameters: conf/base/parameters_simulate.yml (`simulate.active_stereo`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache

import cv2
import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.geometry import Camera, DepthStream, facing_wall, look_at, rotation_xyz, translation
from depth_denoise.params import Section, check_choice, number
from depth_denoise.rig.scene import NOTHING, RayHits, Scene, surface_albedo

SGBM_MODES = {"sgbm": cv2.STEREO_SGBM_MODE_SGBM, "3way": cv2.STEREO_SGBM_MODE_SGBM_3WAY,
              "hh": cv2.STEREO_SGBM_MODE_HH, "hh4": cv2.STEREO_SGBM_MODE_HH4}


INTEL_SUBPIXEL = 0.08  # px: Intel's D4 sub-pixel RMS ("Tuning depth cameras for best performance")


def intel_rms_mm(z_m: float, fx: float, baseline_m: float, subpixel: float = INTEL_SUBPIXEL) -> float:
    """Intel's depth RMS model (mm) of a stereo pair (focal `fx` px, `baseline_m`) at `z_m`
    metres: z² subpixel / (f b)."""
    return 1000.0 * z_m**2 * subpixel / (fx * baseline_m)


def plane_residual_rms(error: np.ndarray) -> float:
    """RMS (mm) of a depth error image (h,w) mm after the best plane through it, over its finite
    pixels: how Intel measures depth RMS on a flat wall."""
    v, u = np.nonzero(np.isfinite(error))
    design = np.column_stack([u, v, np.ones_like(u)]).astype(float)
    coefficients, *_ = np.linalg.lstsq(design, error[v, u], rcond=None)
    return float(np.sqrt(np.mean((error[v, u] - design @ coefficients) ** 2)))


@dataclass(frozen=True)
class IrMaterial:
    """How a surface class reflects the projector's 850 nm light."""

    reflectance: float = number(minimum=0, maximum=1)  # diffuse IR albedo
    specular: float = number(minimum=0, maximum=1)  # share of the light reflected in the glossy lobe
    shininess: float = number(minimum=0)  # the lobe's Blinn-Phong exponent (larger: tighter highlights)
    subsurface_mm: float = number(minimum=0)  # the dots seen this far below the surface (translucency)
    spread_px: float = number(minimum=0)  # ... and blurred over this σ (native px); 0: opaque


#: the draws of a unit whose calibration is left null: uniform within ± these (see UnitCalibration)
UNIT_DRAW_BOUNDS = {"disparity_offset_px": 0.15, "baseline_scale": 0.01, "vertical_px": 0.5,
                    "color_rotation_deg": 0.1, "color_translation_mm": 0.5}


@dataclass(frozen=True)
class UnitCalibration:
    """`simulate.active_stereo.device`: how one unit's optics differ from its factory calibration,
    which the matcher and the alignment assume. A null value is drawn once from `seed`, uniformly
    within ± `UNIT_DRAW_BOUNDS`, which keep the bias within Intel's Z-accuracy (≤ 2 % to 2 m:
    1 % of baseline scale plus 0.15 px at f b = 32 px m); the parameters' own ranges are physical.

    A disparity offset δ biases depth by about -z² δ / (f b); a baseline scale s by z (1/s - 1); a
    vertical misalignment moves the right image off the rows the matcher searches."""

    seed: int
    disparity_offset_px: float | None = number(minimum=-1.0, maximum=1.0)  # right principal point moved left
    baseline_scale: float | None = number(minimum=0.95, maximum=1.05)  # true baseline / calibrated baseline
    vertical_px: float | None = number(minimum=-2.0, maximum=2.0)  # right image moved down by this
    color_rotation_deg: tuple[float, float, float] | None = number(minimum=-2.0, maximum=2.0)  # depth-to-color
    color_translation_mm: tuple[float, float, float] | None = number(minimum=-10.0, maximum=10.0)  # extrinsic error

    def resolved(self) -> UnitCalibration:
        """Every null value drawn from `seed` (each value from its own stream, so setting one
        leaves the others' draws as they were)."""
        drawn = {}
        for index, (name, bound) in enumerate(UNIT_DRAW_BOUNDS.items()):
            if getattr(self, name) is None:
                rng = np.random.default_rng([self.seed, index])
                size = 3 if name.startswith("color_") else None
                value = rng.uniform(-bound, bound, size) + (1.0 if name == "baseline_scale" else 0.0)
                drawn[name] = tuple(float(x) for x in value) if size else float(value)
        return replace(self, **drawn)

    def color_error(self) -> np.ndarray:
        """4x4 true-from-factory transform of the left imager in the color frame (metres)."""
        T = np.eye(4)
        T[:3, :3] = rotation_xyz(np.radians(self.color_rotation_deg))
        T[:3, 3] = np.asarray(self.color_translation_mm) / 1000.0
        return T

    def right_imager(self, imager: Camera) -> Camera:
        """The right imager as it really is: its principal point off by the offset and the row."""
        return replace(imager, cx=imager.cx - self.disparity_offset_px, cy=imager.cy + self.vertical_px)


@dataclass(frozen=True)
class Projector:
    """The static dot projector."""

    offset_m: tuple[float, float, float]  # origin in the left imager's frame
    field_deg: tuple[float, float]  # horizontal, vertical field of projection
    dots: int  # spots over the field
    dot_sigma_px: float  # a spot's blur σ in native imager px (at the imager's angular pitch)
    dot_spread: float  # relative spread of the spots' intensities
    seed: int  # the pattern (fixed per device, not per frame)


@dataclass(frozen=True)
class Matcher:
    """OpenCV StereoSGBM settings (native px)."""

    mode: str  # sgbm | 3way | hh | hh4
    num_disparities: int  # search range from 0; sets the minimum depth f b / num_disparities
    block_size: int  # odd
    p1: int  # smoothness penalty for a disparity change of 1, per block pixel
    p2: int  # ... and of more than 1
    uniqueness_ratio: int  # percent the best cost must beat the second best by
    disp12_max_diff: int  # left-right consistency, px
    speckle_window: int  # blobs of fewer pixels are dropped ...
    speckle_range: int  # ... when their disparity varies less than this (px)
    pre_filter_cap: int
    texture_threshold: float  # minimum IR standard deviation (DN, 10-bit) in the block
    refine_samples: int  # sub-pixel refinement: costs at 2 n + 1 shifts within ±0.5 px (0: SGBM's own)
    subpixel_locking_px: float = number(minimum=0, maximum=0.25)  # the estimator's pull to whole pixels (peak)
    subpixel_step: float  # the disparity's output step, px

    def __post_init__(self) -> None:
        check_choice(self.mode, tuple(SGBM_MODES), "simulate.active_stereo.matcher.mode")
        if self.num_disparities <= 0 or self.num_disparities % 16:
            raise InputError("parameter simulate.active_stereo.matcher.num_disparities must be a positive multiple "
                             f"of 16, got {self.num_disparities}")
        if self.block_size < 1 or self.block_size % 2 == 0:
            raise InputError(f"parameter simulate.active_stereo.matcher.block_size must be odd, got {self.block_size}")

    def create(self) -> cv2.StereoSGBM:
        return cv2.StereoSGBM.create(
            minDisparity=0, numDisparities=self.num_disparities, blockSize=self.block_size,
            P1=self.p1 * self.block_size**2, P2=self.p2 * self.block_size**2, disp12MaxDiff=self.disp12_max_diff,
            preFilterCap=self.pre_filter_cap, uniquenessRatio=self.uniqueness_ratio,
            speckleWindowSize=self.speckle_window, speckleRange=self.speckle_range, mode=SGBM_MODES[self.mode])


@dataclass(frozen=True)
class ActiveStereoModel(Section):
    """The LQ camera (RealSense D435) as an active-stereo pair; see the module docstring."""

    SECTION = "simulate.active_stereo"

    imager: Camera  # each IR imager, native resolution (rectified pair)
    imager_offset_m: tuple[float, float, float]  # left imager origin in the color camera's frame
    baseline_m: float = number(above=0)  # right imager at +x of the left, as calibrated
    device: UnitCalibration  # how this unit differs from its calibration
    projector: Projector
    dot_irradiance: float = number(above=0)  # a spot's peak on a white surface 1 m away, in full scales of the ADC ...
    ambient: float  # ... and the ambient IR, in the same units
    speckle_contrast: float  # σ / mean of the laser speckle on the dots, independent per imager
    exposure_percentile: float  # auto exposure puts this percentile of the left image ...
    exposure_target: float  # ... at this fraction of full scale
    max_gain: float = number(above=0)  # the most auto exposure may amplify (longest exposure × gain)
    full_well_e: float = number(above=0)  # electrons at full scale (shot noise)
    read_noise_e: float  # read noise, electrons
    adc_bits: int
    materials: Mapping[str, IrMaterial]
    object_materials: Mapping[str, str]  # YCB name → material; others "default"
    matcher: Matcher
    depth_unit_mm: float = number(above=0)  # z16 unit

    def __post_init__(self) -> None:
        unknown = set(self.object_materials.values()) - set(self.materials)
        if unknown or not {"default", "table", "wall", "board"} <= set(self.materials):
            raise InputError("parameter simulate.active_stereo.materials needs 'default', 'table', 'wall', 'board' "
                             f"and every material of object_materials (missing: "
                             f"{sorted(unknown | ({'default', 'table', 'wall', 'board'} - set(self.materials)))})")


    def rms_mm(self, z_m: float) -> float:
        """Intel's depth RMS model at `z_m` metres for this pair (`intel_rms_mm`)."""
        return intel_rms_mm(z_m, self.imager.fx, self.baseline_m)

    @cached_property
    def unit(self) -> UnitCalibration:
        """`device` with its null values drawn."""
        return self.device.resolved()

    def bias_mm(self, z_m: float) -> float:
        """The depth bias (mm) the unit's calibration predicts on a surface `z_m` metres away:
        f b / (f b s / z + δ) - z."""
        fb = self.imager.fx * self.baseline_m
        return 1000.0 * (z_m / (self.unit.baseline_scale + self.unit.disparity_offset_px * z_m / fb) - z_m)

    def depth_imagers(self, scale: float) -> list[Camera]:
        """The cameras it ray casts besides the color camera's (both IR imagers, always native)."""
        return [self.imager, self.unit.right_imager(self.imager)]

    # --- rendering -------------------------------------------------------------------------

    def depth_stream(self, scale: float) -> DepthStream:
        """The left imager and its factory pose in the color camera's frame, as the unit's
        calibration records it (`scale` is not used: the IR pair runs at its native size)."""
        return DepthStream(self.imager, translation(np.array(self.imager_offset_m)))

    def render(self, scene: Scene, T_world_from_color: np.ndarray, scale: float,
               rng: np.random.Generator) -> np.ndarray:
        """Depth (h,w) float32 mm in the left imager's view (NaN: no depth), as the D435 streams
        it before its registration to color (`depth_stream`): the left imager really sits at the
        factory pose moved by the unit's extrinsic error. `scale` is not used."""
        factory = self.depth_stream(scale).T_color_from_depth
        return self.depth(scene, T_world_from_color @ factory @ self.unit.color_error(), rng)[0]

    def wall_depth(self, distance_m: float, yaw_deg: float, texture_frequency: float,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """The depth stream (h,w) mm of a textured wall `distance_m` away along the left imager's
        axis, turned `yaw_deg` from square, as Intel measures depth RMS; and its true depth."""
        pose = look_at(*facing_wall(distance_m, yaw_deg))
        depth, hits = self.depth(Scene([], distance_m, texture_frequency, table=False), pose, rng)
        return depth, hits.depth

    def depth(self, scene: Scene, T_world_from_left: np.ndarray,
              rng: np.random.Generator) -> tuple[np.ndarray, RayHits]:
        """Depth (h,w) float32 mm in the left imager (NaN: no match) and the left imager's hits."""
        left, right, hits = self.ir_pair(scene, T_world_from_left, rng)
        fb = np.float32(self.imager.fx * self.baseline_m * 1000.0 / self.depth_unit_mm)
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = np.round(fb / self.disparity(left, right)) * np.float32(self.depth_unit_mm)
        return depth.astype(np.float32), hits

    def ir_pair(self, scene: Scene, T_world_from_left: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, RayHits]:
        """The left and right IR images (h,w) uint16, `adc_bits` deep, and the left imager's hits;
        the right imager posed and aimed as the unit really is."""
        baseline = self.baseline_m * self.unit.baseline_scale
        T_world_from_right = T_world_from_left @ translation(np.array([baseline, 0.0, 0.0]))
        projector = T_world_from_left @ translation(np.array(self.projector.offset_m))
        left = scene.cast(self.imager, T_world_from_left)
        right = scene.cast(self.unit.right_imager(self.imager), T_world_from_right)
        radiance = [self._radiance(scene, hits, projector, pose[:3, 3], rng)
                    for hits, pose in ((left, T_world_from_left), (right, T_world_from_right))]
        level = np.percentile(radiance[0], self.exposure_percentile)
        gain = min(self.max_gain, self.exposure_target / level) if level > 0 else self.max_gain
        full_scale = 2**self.adc_bits - 1
        images = []
        for value in radiance:
            electrons = rng.poisson(np.clip(value * gain, 0.0, 1.0) * self.full_well_e).astype(np.float32)
            electrons += np.float32(self.read_noise_e) * rng.standard_normal(value.shape, dtype=np.float32)
            digital = np.rint(electrons * np.float32(full_scale / self.full_well_e))
            images.append(np.clip(digital, 0, full_scale).astype(np.uint16))
        return images[0], images[1], left

    def _radiance(self, scene: Scene, hits: RayHits, T_world_from_projector: np.ndarray, eye: np.ndarray,
                  rng: np.random.Generator) -> np.ndarray:
        """(h,w) float32 light the imager at `eye` (3,) receives per pixel, in ADC full scales at
        unit gain: the dots and the ambient light reflected diffusely, the dots' glossy lobe."""
        names = ["default", "table", "wall", "board"] + [self.object_materials.get(p.name, "default")
                                                          for p in scene.placements]
        optics = [self.materials[name] for name in names]
        index = hits.labels.astype(np.intp) - NOTHING  # per label (NOTHING, TABLE, ...): its material

        def per_pixel(field: str) -> np.ndarray:
            return np.array([getattr(o, field) for o in optics], np.float32)[index]

        origin = T_world_from_projector[:3, 3].astype(np.float32)
        points, normals = hits.points, hits.normals
        with np.errstate(invalid="ignore", divide="ignore"):
            towards = origin - points
            distance2 = np.einsum("...i,...i->...", towards, towards)
            towards /= np.sqrt(distance2)[..., None]
            cos_projector = np.abs(np.einsum("...i,...i->...", normals, towards))
            eye = eye.astype(np.float32)
            seen = points.copy()  # where each pixel sees the dots: below a translucent surface
            subsurface = per_pixel("subsurface_mm")
            below = subsurface > 0
            seen[below] += _unit(points[below] - eye) * (subsurface[below] / np.float32(1000.0))[:, None]
            local = (seen - origin) @ T_world_from_projector[:3, :3].astype(np.float32)
            pattern, camera = _pattern(self.projector, self.imager.fx)
            u, v = camera.project(local)
        lit = scene.visible_from(points, origin) & (local[..., 2] > 0)
        dots = cv2.remap(pattern, np.where(lit, u, -1).astype(np.float32), np.where(lit, v, -1).astype(np.float32),
                         cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        irradiance = np.where(lit, dots * cos_projector / distance2, 0.0).astype(np.float32)
        if self.speckle_contrast > 0:  # the laser light's speckle, different in each imager's view
            grain = cv2.GaussianBlur(rng.standard_normal(irradiance.shape, dtype=np.float32), (0, 0), 0.7)
            irradiance *= np.clip(1.0 + np.float32(self.speckle_contrast / grain.std()) * grain, 0.0, None)
        for spread in sorted({o.spread_px for o in optics} - {0.0}):
            spreading = np.array([o.spread_px == spread for o in optics])[index]
            irradiance = np.where(spreading, cv2.GaussianBlur(irradiance, (0, 0), spread), irradiance)

        dots_light = np.float32(self.dot_irradiance) * irradiance
        specular = per_pixel("specular")
        albedo = per_pixel("reflectance") * surface_albedo(hits, scene)
        value = (1.0 - specular) * albedo * (dots_light + np.float32(self.ambient))
        glossy = specular > 0  # the normalized Blinn-Phong lobe about the half vector, towards this imager
        view = _unit(points[glossy] - eye)
        normal = normals[glossy] * -np.sign(np.einsum("ij,ij->i", normals[glossy], view))[:, None]
        cos_half = np.clip(np.einsum("ij,ij->i", normal, _unit(towards[glossy] - view)), 0.0, 1.0)
        shininess = per_pixel("shininess")[glossy]
        value[glossy] += specular[glossy] * (shininess + 8) / 8 * cos_half**shininess * dots_light[glossy]
        return np.where(hits.labels != NOTHING, value, 0.0).astype(np.float32)

    def disparity(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """Disparity (h,w) float32 native px of the left image in `matcher.subpixel_step` steps
        (NaN: no match): SGBM on the 8 high bits, refined on the full-depth images, then pulled
        towards whole pixels by `matcher.subpixel_locking_px` sin(2π d) as the D4's default
        estimator is (Intel's sub-pixel linearity paper: its tuning makes it 3-5x more linear)."""
        matcher = self.matcher
        shift = self.adc_bits - 8
        left8, right8 = (np.right_shift(image, shift).astype(np.uint8) for image in (left, right))
        raw = matcher.create().compute(left8, right8)
        disparity = raw.astype(np.float32) / np.float32(cv2.StereoMatcher_DISP_SCALE)
        block = (matcher.block_size, matcher.block_size)
        image, other = left.astype(np.float32), right.astype(np.float32)
        mean = cv2.boxFilter(image, -1, block)
        std = np.sqrt(np.maximum(cv2.boxFilter(image * image, -1, block) - mean * mean, 0.0))
        valid = (raw > 0) & (std >= matcher.texture_threshold)
        disparity = _refine(image, other, np.where(valid, disparity, 0.0), block, matcher.refine_samples)
        disparity -= np.float32(matcher.subpixel_locking_px) * np.sin(np.float32(2 * np.pi) * disparity)
        step = np.float32(matcher.subpixel_step)
        return np.where(valid & (disparity > 0), np.round(disparity / step) * step, np.nan).astype(np.float32)


def _unit(vectors: np.ndarray) -> np.ndarray:
    """(N,3) float32 vectors scaled to unit length."""
    return vectors / np.sqrt(np.einsum("ij,ij->i", vectors, vectors))[:, None]


def _refine(left: np.ndarray, right: np.ndarray, disparity: np.ndarray, block: tuple[int, int],
            samples: int) -> np.ndarray:
    """Disparity (h,w) px refined to sub-pixel: the squared-difference cost over each block at
    `2 samples + 1` shifts within ±0.5 px of SGBM's estimate (the right image interpolated), its
    minimum and a parabola through it (the parabola over SGBM's whole-pixel costs pulls towards
    whole pixels; sampled finer, the pull is a fraction of a step)."""
    if samples <= 0:
        return disparity
    height, width = left.shape
    columns = np.arange(width, dtype=np.float32)[None, :] - disparity
    rows = np.arange(height, dtype=np.float32)[:, None].repeat(width, axis=1)
    offsets = np.linspace(-0.5, 0.5, 2 * samples + 1, dtype=np.float32)
    costs = np.empty((len(offsets), height, width), np.float32)
    for index, offset in enumerate(offsets):
        warped = cv2.remap(right, columns - offset, rows, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
        costs[index] = cv2.boxFilter((left - warped) ** 2, -1, block)
    best = costs.argmin(axis=0)
    inside = (best > 0) & (best < len(offsets) - 1)  # else the block has too little texture to refine
    best = np.clip(best, 1, len(offsets) - 2)
    low, mid, high = (np.take_along_axis(costs, (best + k)[None], axis=0)[0] for k in (-1, 0, 1))
    curvature = low - 2 * mid + high
    vertex = np.where(curvature > 0, 0.5 * (low - high) / np.maximum(curvature, 1e-12), 0.0)
    step = offsets[1] - offsets[0]
    refined = disparity + offsets[best] + np.clip(vertex, -0.5, 0.5) * step
    return np.where((disparity > 0) & inside, refined, disparity)


@lru_cache(maxsize=4)
def _pattern(projector: Projector, imager_fx: float) -> tuple[np.ndarray, Camera]:
    """The projector's dot image (float32, peak ≈ 1 per spot) and its pinhole camera, sampled at
    the imager's angular pitch."""
    f = float(imager_fx)
    half = np.tan(np.radians(np.asarray(projector.field_deg)) / 2)
    width, height = (int(np.ceil(2 * f * t)) + 1 for t in half)
    camera = Camera(width=width, height=height, fx=f, fy=f, cx=(width - 1) / 2, cy=(height - 1) / 2)
    rng = np.random.default_rng(projector.seed)
    oversample = 4
    fine = np.zeros((height * oversample, width * oversample), np.float32)
    rows = rng.integers(0, fine.shape[0], projector.dots)
    cols = rng.integers(0, fine.shape[1], projector.dots)
    strength = np.clip(1.0 + projector.dot_spread * rng.standard_normal(projector.dots), 0.2, None)
    np.add.at(fine, (rows, cols), strength.astype(np.float32))
    sigma = projector.dot_sigma_px * oversample
    fine = cv2.GaussianBlur(fine, (0, 0), sigma) * np.float32(2 * np.pi * sigma**2)
    pattern = cv2.resize(fine, (width, height), interpolation=cv2.INTER_AREA)
    return pattern, camera
