import numpy as np
import pytest

from depth_denoise.geometry import look_at
from depth_denoise.rig.scene import BOARD, Board, Scene
from depth_denoise.rig.sensors import AdditiveStereoModel, StructuredLightModel
from depth_denoise.rig.simulated import SimulatedRig


@pytest.fixture
def rig(simulate_params, rig_params) -> SimulatedRig:
    """The rig with the additive LQ model (the active-stereo one: test_active_stereo.py)."""
    return SimulatedRig.from_params({**simulate_params, "resolution_scale": 0.25, "lq_model": "additive"}, rig_params)


@pytest.mark.parametrize("distance_m", [0.6, 1.0])
def test_additive_flat_wall_noise_matches_its_model(rig, distance_m):
    pair, lq_truth, hq_truth = rig.render_wall(distance_m)
    h, w = lq_truth.shape
    centre = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
    lq_rms = np.sqrt(np.nanmean((pair.lq_depth - lq_truth)[centre] ** 2))
    assert lq_rms == pytest.approx(rig.stereo.rms_mm(distance_m), rel=0.15)
    hq_rms = np.sqrt(np.nanmean((pair.hq_depth - hq_truth) ** 2))
    assert hq_rms < 0.5 and hq_rms == pytest.approx(rig.structured_light.sigma_mm, rel=0.15)


def test_rms_grows_with_the_square_of_distance(rig):
    near, far = rig.stereo.rms_mm(0.5), rig.stereo.rms_mm(2.0)
    assert far / near == pytest.approx(16.0, rel=0.1)  # the quantization floor keeps it a bit below


def occluder_scene() -> tuple[Scene, np.ndarray]:
    """A 10 cm square 0.5 m in front of the camera, a wall at 1 m; the camera looks along +y."""
    camera = look_at(np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0]))
    pose = camera.copy()
    pose[:3, 3] = [0.0, 0.5, 1.0]
    board = Board(pose=pose, size=(0.1, 0.1), image=np.full((8, 8), 200, np.uint8))
    return Scene([], 1.0, 60.0, board, table=False), camera


def band_sides(depth: np.ndarray, labels: np.ndarray, width: int) -> tuple[int, int]:
    """Invalid pixels within `width` columns left and right of the occluder, over its rows."""
    left = right = 0
    for row in np.flatnonzero((labels == BOARD).any(axis=1)):
        columns = np.flatnonzero(labels[row] == BOARD)
        left += np.isnan(depth[row, max(columns[0] - width, 0) : columns[0]]).sum()
        right += np.isnan(depth[row, columns[-1] + 1 : columns[-1] + 1 + width]).sum()
    return left, right


def test_stereo_occlusion_band_lies_on_the_side_away_from_the_second_imager(rig, simulate_params):
    quiet = {**simulate_params["additive"], "dropout": 0.0, "projector_shadow_dropout": 0.0}
    stereo = AdditiveStereoModel.from_params(quiet)
    scene, pose = occluder_scene()
    hits = scene.cast(rig.lq, pose)
    depth = stereo.depth_stream(0.25).registered(stereo.render(scene, pose, 0.25, np.random.default_rng(0)), rig.lq)
    left, right = band_sides(depth, hits.labels, width=25)
    assert left > 100 and right < left / 10  # the second imager is at +x: the band is on the left


def test_projector_shadow_falls_on_the_side_away_from_the_projector(rig, simulate_params):
    structured = StructuredLightModel.from_params({**simulate_params["hq_noise"], "dropout": 0.0})
    assert structured.projector_offset_m[0] < 0  # the projector is at -x of the HQ camera ...
    scene, pose = occluder_scene()
    hits = scene.cast(rig.hq, pose)
    depth = structured.render(scene, hits, pose, np.random.default_rng(0))
    left, right = band_sides(depth, hits.labels, width=60)
    assert right > 100 and left < right / 10  # ... so the shadow is on the right


def test_material_ranges_must_cover_every_material(simulate_params):
    noise = {**simulate_params["additive"], "object_materials": {"025_mug": "glass"}}
    with pytest.raises(ValueError, match=r"material_bias_mm needs .* \(missing: \['glass'\]\)"):
        AdditiveStereoModel.from_params(noise)
    with pytest.raises(ValueError, match="simulate.additive.baseline_m must be a number > 0"):
        AdditiveStereoModel.from_params({**simulate_params["additive"], "baseline_m": 0})
