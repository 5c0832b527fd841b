import numpy as np
import pytest

from depth_denoise.augmentation import AugmentParams, augment_frame, prepare_source, sample_transform, split_frame_ids
from depth_denoise.frames import Frame
from depth_denoise.geometry import Camera, rescale, valid_depth

CAMERA = Camera(width=200, height=160, fx=180.0, fy=180.0, cx=99.5, cy=79.5)
PARAMS = AugmentParams(num_augmentations=3, max_rotation_deg=5.0, max_translation_m=0.1, min_visible_fraction=0.5,
                       max_tries=10, context_px=None, lq_depth_step_mm=None, hq_depth_step_mm=None, seed=0)


def square_frame(rng: np.random.Generator) -> Frame:
    """A fronto-parallel 60x60 px square at 0.5 m in front of a wall at 1 m."""
    depth = np.full(CAMERA.shape, 1000.0, dtype=np.float32)
    mask = np.zeros(CAMERA.shape, dtype=bool)
    mask[50:110, 70:130] = True
    depth[mask] = 500.0
    rgb = rng.integers(0, 256, (*CAMERA.shape, 3), dtype=np.uint8)
    lq = depth + rng.normal(0, 2, CAMERA.shape).astype(np.float32)
    lq[rng.random(CAMERA.shape) < 0.02] = np.nan
    return Frame(lq_rgb=rgb, lq_depth=lq, hq_rgb=rgb[::-1].copy(), hq_depth=depth, mask=mask)


def test_the_identity_reproduces_the_pair():
    frame = square_frame(np.random.default_rng(0))
    same = augment_frame(prepare_source(frame, CAMERA), np.eye(4))
    for name in ("lq", "hq"):
        depth = getattr(frame, f"{name}_depth")
        valid = valid_depth(depth)
        # the depth carried to the pixel centres moves by float32 rounding only
        np.testing.assert_allclose(getattr(same, f"{name}_depth")[valid], depth[valid], atol=1e-3)
        np.testing.assert_array_equal(getattr(same, f"{name}_rgb")[valid], getattr(frame, f"{name}_rgb")[valid])
    np.testing.assert_array_equal(same.mask, frame.mask)  # the HQ depth covers every mask pixel


def test_a_source_at_the_networks_scale_is_the_frame_as_the_network_sees_it():
    frame = square_frame(np.random.default_rng(3))
    source = prepare_source(frame, CAMERA, scale=0.5)
    assert source.camera == CAMERA.scaled(0.5) and source.frame.lq_depth.shape == (80, 100)
    for key, values in source.frame.arrays().items():  # augmentation 0: the frame rescaled
        np.testing.assert_array_equal(values, rescale(getattr(frame, key), 0.5))
    moved = augment_frame(source, np.eye(4))  # the identity at that scale reproduces it
    valid = valid_depth(source.frame.hq_depth)
    np.testing.assert_allclose(moved.hq_depth[valid], source.frame.hq_depth[valid], atol=1e-3)
    np.testing.assert_array_equal(moved.mask, source.frame.mask)
    T = np.eye(4)
    T[0, 3] = 0.02  # 2 cm to the right: 7.2 px at full size at 0.5 m, 3.6 px at half
    full, half = augment_frame(prepare_source(frame, CAMERA), T), augment_frame(source, T)
    assert (half.mask == rescale(full.mask, 0.5)).mean() > 0.99  # the same motion at either scale, up to
    assert half.mask.sum() == pytest.approx(rescale(full.mask, 0.5).sum(), rel=0.05)  # the outline's rounding


def test_moving_along_the_optical_axis_scales_the_objects_as_the_pinhole_predicts():
    frame = square_frame(np.random.default_rng(1))
    T = np.eye(4)
    T[2, 3] = 0.1  # 10 cm away: the square at 0.5 m appears (0.5 / 0.6)² as large
    farther = augment_frame(prepare_source(frame, CAMERA), T)
    assert farther.mask.sum() / frame.mask.sum() == pytest.approx((0.5 / 0.6) ** 2, rel=0.05)
    assert np.nanmedian(farther.hq_depth[farther.mask]) == pytest.approx(600.0)
    T[2, 3] = -0.1  # nearer: larger by (0.5 / 0.4)², with no splatting holes inside
    nearer = augment_frame(prepare_source(frame, CAMERA), T)
    assert nearer.mask.sum() / frame.mask.sum() == pytest.approx((0.5 / 0.4) ** 2, rel=0.05)
    assert np.isfinite(nearer.hq_depth[nearer.mask]).mean() > 0.99


def test_moving_only_the_objects_matches_moving_the_whole_frame_on_them():
    frame = square_frame(np.random.default_rng(5))
    T = sample_transform(np.random.default_rng(6), np.array([0.0, 0.0, 0.5]), PARAMS)
    whole, objects = (augment_frame(prepare_source(frame, CAMERA), T),
                      augment_frame(prepare_source(frame, CAMERA, context_px=8), T))
    assert (whole.mask == objects.mask).mean() > 0.999  # a pixel on the outline may differ
    both = whole.mask & objects.mask
    assert (np.isfinite(whole.hq_depth[both]) == np.isfinite(objects.hq_depth[both])).mean() > 0.99
    finite = both & np.isfinite(whole.hq_depth) & np.isfinite(objects.hq_depth)
    # the same up to the centre correction at the crop's border, which sees fewer neighbours
    np.testing.assert_allclose(whole.hq_depth[finite], objects.hq_depth[finite], atol=0.05)
    assert np.isnan(objects.hq_depth).sum() > np.isnan(whole.hq_depth).sum()  # the wall stayed behind


def euler_xyz(R: np.ndarray) -> np.ndarray:
    """Angles (x, y, z) of R = Rz Ry Rx."""
    return np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(R[2, 0]), np.arctan2(R[1, 0], R[0, 0])])


def test_every_sampled_transform_lies_within_the_bounds():
    rng = np.random.default_rng(2)
    centre = np.array([0.05, -0.02, 0.7])
    angles, shifts = [], []
    for _ in range(2000):
        T = sample_transform(rng, centre, PARAMS)
        assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
        angles.append(np.degrees(euler_xyz(T[:3, :3])))
        shifts.append(T[:3, :3] @ centre + T[:3, 3] - centre)  # where the centre goes
    angles, distances = np.abs(angles), np.linalg.norm(shifts, axis=1)
    assert angles.max() <= 5.0 + 1e-9 and angles.max() > 4.9  # the whole range is used
    assert distances.max() <= 0.1 + 1e-12 and distances.max() > 0.098  # at most 10 cm in all, as in the paper
    assert np.median(distances) == pytest.approx(0.1 * 0.5 ** (1 / 3), rel=0.05)  # uniform in the ball
    assert np.abs(np.mean(shifts, axis=0)).max() < 0.003  # no direction preferred


def test_split_is_seeded_disjoint_and_checked():
    ids = [f"{i:05d}" for i in range(40)]
    split = split_frame_ids(ids, [0.8, 0.1, 0.1], seed=3)
    assert (len(split["train"]), len(split["val"]), len(split["test"])) == (32, 4, 4)
    assert sorted(split["train"] + split["val"] + split["test"]) == ids
    assert split == split_frame_ids(ids, [0.8, 0.1, 0.1], seed=3)
    assert split != split_frame_ids(ids, [0.8, 0.1, 0.1], seed=4)
    with pytest.raises(ValueError, match=r"dataset.split.fractions must be three .* summing to 1"):
        split_frame_ids(ids, [0.8, 0.1, 0.2], 0)
    few = split_frame_ids(ids[:5], [0.9, 0.05, 0.05], 0)  # the paper's fractions on a try of 5 frames
    assert (len(few["train"]), len(few["val"]), len(few["test"])) == (3, 1, 1)
    three = split_frame_ids(ids[:3], [0.2, 0.4, 0.4], 0)  # rounding gives 1 + 1 + 1: train keeps one
    assert (len(three["train"]), len(three["val"]), len(three["test"])) == (1, 1, 1)
    with pytest.raises(ValueError, match="dataset.split needs 3 frames .* got 2"):
        split_frame_ids(ids[:2], [0.9, 0.05, 0.05], 0)


def test_fewer_training_frames_are_among_more_and_leave_val_and_test_as_they_were():
    """dataset.split.train_frames: a learning curve's points on the same evaluation frames."""
    from depth_denoise.augmentation.split import SplitParams

    ids = [f"{i:05d}" for i in range(40)]
    whole = split_frame_ids(ids, [0.8, 0.1, 0.1], seed=3)
    small, large = (split_frame_ids(ids, [0.8, 0.1, 0.1], 3, n) for n in (8, 20))
    assert len(small["train"]) == 8 and len(large["train"]) == 20 and set(small["train"]) < set(large["train"])
    assert set(large["train"]) < set(whole["train"]) and split_frame_ids(ids, [0.8, 0.1, 0.1], 3, 99) == whole
    assert all(part[key] == whole[key] for part in (small, large) for key in ("val", "test", "test_unseen"))
    with pytest.raises(ValueError, match="dataset.split.train_frames must be an integer >= 1 or null, got 0"):
        SplitParams.from_params({"fractions": [0.8, 0.1, 0.1], "seed": 0, "train_frames": 0})


@pytest.mark.parametrize(("change", "message"), [
    ({"num_augmentations": -1}, "num_augmentations must be an integer >= 0"),
    ({"max_rotation_deg": -5.0}, "max_rotation_deg must be a number >= 0"),
    ({"max_translation_m": -0.1}, "max_translation_m must be a number >= 0"),
    ({"context_px": -1}, "context_px must be an integer >= 0 or null"),
    ({"lq_depth_step_mm": 0}, "lq_depth_step_mm must be a number > 0 or null"),
])
def test_bad_augmentation_parameters_are_named(change, message):
    params = {"num_augmentations": 2, "max_rotation_deg": 5.0, "max_translation_m": 0.1, "min_visible_fraction": 0.5,
              "max_tries": 10, "context_px": 32, "lq_depth_step_mm": 0.25, "hq_depth_step_mm": None, "seed": 0}
    with pytest.raises(ValueError, match=f"dataset.augment.{message}"):
        AugmentParams.from_params({**params, **change})


def test_lq_color_travels_where_the_lq_depth_is_missing():
    frame = square_frame(np.random.default_rng(7))
    missing = np.isnan(frame.lq_depth) & frame.mask
    assert missing.sum() > 20
    T = np.eye(4)
    T[0, 3] = 0.01  # 1 cm to the right: about 20 px at 0.5 m
    moved = augment_frame(prepare_source(frame, CAMERA), T)
    objects = moved.mask & np.isfinite(moved.hq_depth)
    assert (moved.lq_rgb[objects].sum(axis=1) > 0).mean() > 0.99  # color everywhere on the objects ...
    assert np.isnan(moved.lq_depth[objects]).mean() == pytest.approx(missing.sum() / frame.mask.sum(), abs=0.01)


def test_the_stored_and_the_online_augmentations_are_the_same_samples(tmp_path):
    from depth_denoise.augmentation import Augmenter, augment_store
    from depth_denoise.frames import FrameStore, FrameStream, write_frame_store
    from depth_denoise.model.data import AugmentingDataset, FrameDataset
    from depth_denoise.parallel import Parallel

    rng = np.random.default_rng(8)
    ids = ["a", "b", "c"]
    write_frame_store(tmp_path / "masked.zarr", FrameStream(ids, CAMERA, np.eye(4), iter(
        [square_frame(rng) for _ in ids]), with_mask=True))
    masked = FrameStore(tmp_path / "masked.zarr")
    split = {"train": ["a", "c"], "val": ["b"], "test": [], "masked_store": masked.store_id}
    params = AugmentParams(**{**PARAMS.__dict__, "lq_depth_step_mm": 0.25, "hq_depth_step_mm": 0.0625})
    for name, online in (("stored.zarr", False), ("online.zarr", True)):
        write_frame_store(tmp_path / name, augment_store(masked, split, params, 0.5, online, Parallel(2)))
    stored, online = FrameStore(tmp_path / "stored.zarr"), FrameStore(tmp_path / "online.zarr")
    assert stored.lq_camera == CAMERA.scaled(0.5) and len(stored) == 2 * 4  # written at the network's scale
    assert len(online) == 0 and online.made_from["online"] and online.made_from["augment"] == stored.made_from[
        "augment"]
    lq = stored.group["lq_depth"][:]
    assert np.array_equal(lq[np.isfinite(lq)] * 4, np.round(lq[np.isfinite(lq)] * 4))  # 1/4 mm steps
    shape = CAMERA.scaled(0.5).shape
    from_store = FrameDataset(stored, stored.frame_ids, shape, 1000.0, False)
    drawn = AugmentingDataset(Augmenter.from_store(online, masked), split["train"], shape, 1000.0, False)
    assert len(drawn) == len(from_store)
    for item in range(len(drawn)):  # sample for sample, the same tensors
        for key, values in from_store[item].items():
            assert np.array_equal(values.numpy(), drawn[item][key].numpy(), equal_nan=True), (item, key)
