"""The active-stereo D435: dot pattern, IR pair and SGBM, on scenes whose truth is known."""

import cv2
import numpy as np
import pytest

from depth_denoise.geometry import align_to_color, look_at, translation
from depth_denoise.rig.active_stereo import ActiveStereoModel, plane_residual_rms
from depth_denoise.rig.scene import BOARD, WALL, Scene
from tests.helpers import parameters
from tests.rig.test_sensors import occluder_scene

#: a unit exactly as its calibration says
PERFECT = {"disparity_offset_px": 0.0, "baseline_scale": 1.0, "vertical_px": 0.0,
           "color_rotation_deg": [0.0, 0.0, 0.0], "color_translation_mm": [0.0, 0.0, 0.0]}


def with_unit(simulate_params: dict, **unit: object) -> dict:
    """The simulate parameters with a unit that is perfect but for `unit`."""
    stereo = simulate_params["active_stereo"]
    return {**simulate_params, "active_stereo": {**stereo, "device": {**stereo["device"], **PERFECT, **unit}}}


@pytest.fixture
def simulate_params() -> dict:
    """conf/base simulate parameters: the D435 as it is simulated by default."""
    return parameters("simulate")


@pytest.fixture
def model(simulate_params) -> ActiveStereoModel:
    return ActiveStereoModel.from_params(with_unit(simulate_params)["active_stereo"])


def wall_error(model: ActiveStereoModel, distance_m: float, yaw_deg: float = 5.0) -> np.ndarray:
    """Depth - truth (mm) of the depth stream (the left imager) over the middle half of a wall
    `distance_m` away, turned `yaw_deg` from square (a real wall is never quite square)."""
    depth, truth = model.wall_depth(distance_m, yaw_deg, 60.0, np.random.default_rng(0))
    h, w = depth.shape
    return (depth - truth)[h // 4 : 3 * h // 4, w // 4 : 3 * w // 4]


@pytest.mark.parametrize(("distance_m", "depth_unit_mm"), [(0.3, 0.1), (0.5, 1.0), (1.5, 1.0)])
def test_a_textured_wall_comes_out_flat_within_intels_rms_model(simulate_params, distance_m, depth_unit_mm):
    """Intel's RMS model describes the depth stream, before its alignment to color, and the
    matching alone: near the camera the 1 mm unit's rounding (0.29 mm RMS) exceeds it, so there the
    stream carries 0.1 mm units, as Intel advises for near range."""
    stereo = with_unit(simulate_params)["active_stereo"]
    model = ActiveStereoModel.from_params({**stereo, "depth_unit_mm": depth_unit_mm})
    error = wall_error(model, distance_m)
    assert np.isfinite(error).mean() > 0.95  # at 0.3 m, 3.6 % of the matches fail, scattered over the wall
    expected = model.rms_mm(distance_m)  # z² 0.08 / (f b)
    assert plane_residual_rms(error) == pytest.approx(expected, rel=0.3)
    assert abs(np.nanmean(error)) < 2 * expected  # a perfect unit: depth = f b / d of the true geometry


def test_a_step_edge_fattens_the_foreground_and_leaves_the_occlusion_band_on_the_left(model):
    scene, pose = occluder_scene()  # a square 0.5 m away before a wall at 1 m
    depth, hits = model.depth(scene, pose, np.random.default_rng(0))
    lost_left = lost_right = fattened_right = 0
    for row in np.flatnonzero((hits.labels == BOARD).any(axis=1)):
        columns = np.flatnonzero(hits.labels[row] == BOARD)
        left, right = depth[row, columns[0] - 12 : columns[0]], depth[row, columns[-1] + 1 : columns[-1] + 13]
        lost_left += (~(left > 750)).sum()  # wall pixels without the wall's depth: none or the square's
        lost_right += (~(right > 750)).sum()
        fattened_right += (right < 750).sum()
    assert fattened_right > 0  # the matching window carries the square's depth past its edge ...
    assert lost_left > 3 * lost_right  # ... and the right imager (at +x) cannot see the band left of it
    on_square = hits.labels == BOARD
    assert np.nanmedian(np.abs(depth - hits.depth)[on_square]) < 2.0


def test_a_surface_the_projector_cannot_reach_gets_no_depth_in_the_dark(simulate_params):
    projector = {**simulate_params["active_stereo"]["projector"], "offset_m": [0.025, -0.1, 0.0]}  # above
    model = ActiveStereoModel.from_params({**with_unit(simulate_params)["active_stereo"], "ambient": 0.0,
                                           "projector": projector})
    scene, pose = occluder_scene()
    depth, hits = model.depth(scene, pose, np.random.default_rng(0))
    lit = scene.visible_from(hits.points, (pose @ [*projector["offset_m"], 1.0])[:3])
    block = np.ones((model.matcher.block_size,) * 2, np.uint8)
    shadow = cv2.erode(((hits.labels == WALL) & ~lit).astype(np.uint8), block).astype(bool)  # blocks all dark
    assert shadow.sum() > 500
    assert np.isnan(depth[shadow]).mean() > 0.95  # no dots, no ambient light: nothing to match
    searched = np.zeros_like(lit)
    searched[:, model.matcher.num_disparities :] = True  # left of this no disparity can be searched
    assert np.isfinite(depth[(hits.labels == WALL) & lit & searched]).mean() > 0.8  # the dots light the rest


def test_the_same_seed_gives_the_same_ir_images_and_depth(model):
    scene, pose = occluder_scene()
    first, again = (model.ir_pair(scene, pose, np.random.default_rng(3)) for _ in range(2))
    np.testing.assert_array_equal(first[0], again[0])
    np.testing.assert_array_equal(first[1], again[1])
    other = model.ir_pair(scene, pose, np.random.default_rng(4))
    assert not np.array_equal(first[0], other[0])  # the sensor noise is drawn ...
    assert np.corrcoef(first[0].ravel(), other[0].ravel())[0, 1] > 0.9  # ... the dot pattern is the device's


def test_materials_must_cover_every_object_material(simulate_params):
    params = {**simulate_params["active_stereo"], "object_materials": {"025_mug": "glass"}}
    with pytest.raises(ValueError, match=r"active_stereo.materials needs .*\(missing: \['glass'\]\)"):
        ActiveStereoModel.from_params(params)
    matcher = {**simulate_params["active_stereo"]["matcher"], "num_disparities": 90}
    with pytest.raises(ValueError, match="matcher.num_disparities must be a positive multiple of 16, got 90"):
        ActiveStereoModel.from_params({**simulate_params["active_stereo"], "matcher": matcher})


@pytest.mark.parametrize("distance_m", [0.5, 1.0])
def test_a_disparity_offset_biases_depth_by_z_squared_offset_over_f_b(simulate_params, model, distance_m):
    offset = 0.5
    biased = ActiveStereoModel.from_params(with_unit(simulate_params, disparity_offset_px=offset)["active_stereo"])
    f_b = biased.imager.fx * biased.baseline_m
    expected = -(distance_m**2) * offset / f_b * 1000.0  # nearer: the disparity reads δ too large
    bias = np.nanmean(wall_error(biased, distance_m)) - np.nanmean(wall_error(model, distance_m))
    assert bias == pytest.approx(expected, rel=0.1)
    assert biased.bias_mm(distance_m) == pytest.approx(expected, rel=0.05)


def test_a_vertical_misalignment_lowers_the_fill_rate(simulate_params):
    fill = {}
    for rows in (0.0, 2.0):
        model = ActiveStereoModel.from_params(with_unit(simulate_params, vertical_px=rows)["active_stereo"])
        depth, _ = model.wall_depth(1.0, 0.0, 60.0, np.random.default_rng(0))
        fill[rows] = np.isfinite(depth[:, model.matcher.num_disparities :]).mean()
    assert fill[0.0] > 0.99
    assert fill[2.0] < fill[0.0] - 0.004  # the matcher searches rows the right image has left


def highlight_apart_m(model: ActiveStereoModel, distance_m: float) -> float:
    """How far apart (m, along the wall) the brightest parts of the two IR images of a wall
    square to the rig `distance_m` away lie: the intensity-weighted mean column of the brighter
    half of each blurred image, the right one warped onto the left by the wall's disparity."""
    scene = Scene([], distance_m, 60.0, table=False)
    pose = look_at(np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0]))
    left, right, _ = model.ir_pair(scene, pose, np.random.default_rng(0))
    disparity = model.imager.fx * model.baseline_m / distance_m
    columns = np.arange(model.imager.width, dtype=np.float32) - np.float32(disparity)
    rows = np.arange(model.imager.height, dtype=np.float32)
    warped = cv2.remap(right.astype(np.float32), *np.meshgrid(columns, rows), cv2.INTER_LINEAR)  # same wall points
    centres = []
    for image in (left, warped):
        light = cv2.GaussianBlur(image.astype(np.float32), (0, 0), 8)[:, 2 * round(disparity) :]
        weight = np.clip(light - 0.5 * light.max(), 0, None)
        centres.append((weight * np.arange(light.shape[1])).sum() / weight.sum())
    return float((centres[1] - centres[0]) * distance_m / model.imager.fx)


def test_the_two_imagers_see_a_glossy_highlight_at_different_places(simulate_params):
    """Where the mirrored projector appears on a glossy wall depends on the imager (halfway
    between the projector and it, for a mirror): the two see it about b / 2 apart; a matte wall
    is brightest at the same place for both."""
    stereo = with_unit(simulate_params)["active_stereo"]
    glossy = {"reflectance": 0.2, "specular": 0.8, "shininess": 300.0, "subsurface_mm": 0.0, "spread_px": 0.0}

    def wall(material: dict) -> ActiveStereoModel:
        return ActiveStereoModel.from_params({**stereo, "ambient": 0.0,
                                              "materials": {**stereo["materials"], "wall": material}})

    assert highlight_apart_m(wall(glossy), 0.5) > 0.015
    assert abs(highlight_apart_m(wall(stereo["materials"]["wall"]), 0.5)) < 0.005


def test_forward_mapped_registration_leaves_holes_behind_an_edge(model):
    """A square 0.5 m away before a wall at 1 m, seen by a depth imager 15 mm to the right of a
    color camera with its intrinsics: the square moves f b / 0.5 = 19.2 px in the color view, the
    wall 9.6 px, so the 9.6 px of wall left of the square that the depth imager hid get none."""
    imager = model.imager
    depth = np.full(imager.shape, 1000.0, np.float32)
    depth[300:420, 600:700] = 500.0
    aligned = align_to_color(depth, imager, translation(np.array([0.015, 0.0, 0.0])), imager)
    shift = imager.fx * 0.015 / 0.5  # the square's shift between the views, px
    holes = np.isnan(aligned[330:390, 500:800])
    assert holes.sum(axis=1) == pytest.approx(imager.fx * 0.015 * (1 / 0.5 - 1 / 1.0), abs=1.5)
    assert not holes[:, round(600 + shift) - 500 : round(700 + shift) - 500].any()  # the square is filled ...
    assert np.flatnonzero(holes[0])[-1] + 500 == pytest.approx(600 + shift - 1, abs=1.5)  # ... the holes end at it
    assert np.isfinite(aligned[:, 200:500]).all()  # open wall: every color pixel gets depth


def test_a_unit_is_drawn_once_from_its_seed_within_bounds(simulate_params):
    stereo = simulate_params["active_stereo"]
    drawn = {name: None for name in PERFECT}

    def unit(seed: int, **given: object):
        device = {**stereo["device"], **drawn, "seed": seed, **given}
        return ActiveStereoModel.from_params({**stereo, "device": device}).unit

    first, again, other = unit(0), unit(0), unit(1)
    assert first == again and first != other
    assert abs(first.disparity_offset_px) <= 0.15 and abs(first.baseline_scale - 1) <= 0.01
    assert max(abs(np.array(first.color_rotation_deg))) <= 0.1
    assert unit(0, vertical_px=0.7).disparity_offset_px == first.disparity_offset_px  # one set, the rest as drawn
    assert unit(0, vertical_px=0.7).vertical_px == 0.7


@pytest.mark.parametrize(("change", "message"), [
    ({"disparity_offset_px": 5}, "device.disparity_offset_px must be a number >= -1 and <= 1 or null, got 5"),
    ({"baseline_scale": -1.0}, "device.baseline_scale must be a number >= 0.95 and <= 1.05 or null, got -1.0"),
    ({"color_rotation_deg": [0.0, 3.0, 0.0]}, r"device.color_rotation_deg must be a number >= -2 and <= 2, got 3.0"),
])
def test_a_device_parameter_out_of_its_physical_range_is_named(simulate_params, change, message):
    with pytest.raises(ValueError, match=f"parameter simulate.active_stereo.{message}"):
        ActiveStereoModel.from_params(with_unit(simulate_params, **change)["active_stereo"])
