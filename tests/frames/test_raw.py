import numpy as np
import pytest

from depth_denoise.commands import main
from depth_denoise.frames import RawFrames, RawPair, load_raw_pair, save_raw_pair
from depth_denoise.frames.importing import import_original
from depth_denoise.geometry import Camera


def pair(rng: np.random.Generator, lq=(6, 8), hq=(5, 7)) -> RawPair:
    return RawPair(
        lq_rgb=rng.integers(0, 256, (*lq, 3), dtype=np.uint8),
        lq_depth=rng.uniform(300, 900, lq).astype(np.float32),
        hq_rgb=rng.integers(0, 256, (*hq, 3), dtype=np.uint8),
        hq_depth=rng.uniform(300, 900, hq).astype(np.float32),
    )


def test_round_trip_and_zero_depth_becomes_nan(tmp_path):
    original = pair(np.random.default_rng(0))
    raw = {"lq_rgb": original.lq_rgb, "lq_depth": original.lq_depth.astype(np.uint16),
           "hq_rgb": original.hq_rgb, "hq_depth": original.hq_depth}
    raw["lq_depth"][0, 0] = 0
    raw["hq_depth"][1, 1] = np.nan
    np.savez(tmp_path / "a.npz", **raw)
    loaded = load_raw_pair(tmp_path / "a.npz")
    assert loaded.lq_depth.dtype == np.float32 and np.isnan(loaded.lq_depth[0, 0])
    assert np.isnan(loaded.hq_depth[1, 1])
    np.testing.assert_array_equal(loaded.lq_depth[1:], raw["lq_depth"][1:])
    save_raw_pair(tmp_path / "b.npz", loaded)
    again = load_raw_pair(tmp_path / "b.npz")
    np.testing.assert_array_equal(again.hq_rgb, original.hq_rgb)
    np.testing.assert_array_equal(again.lq_depth, loaded.lq_depth)


def test_missing_key_names_the_file_and_key(tmp_path):
    np.savez(tmp_path / "broken.npz", lq_rgb=np.zeros((2, 2, 3), np.uint8), lq_depth=np.ones((2, 2)))
    with pytest.raises(ValueError, match=r"broken.npz: missing key\(s\) hq_rgb, hq_depth"):
        load_raw_pair(tmp_path / "broken.npz")


def test_unreadable_file_is_named(tmp_path):
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(ValueError, match="junk.npz: not a readable .npz"):
        load_raw_pair(tmp_path / "junk.npz")


def test_shapes_that_disagree_with_the_rig_are_named():
    loaded = pair(np.random.default_rng(1))
    lq = Camera(width=8, height=6, fx=5, fy=5, cx=4, cy=3)
    hq = Camera(width=7, height=6, fx=5, fy=5, cx=3, cy=3)
    with pytest.raises(ValueError, match="frame7: hq_rgb is 7x5 but rig.hq is 7x6"):
        loaded.check_cameras(lq, hq, "frame7")


def test_folder_lists_pairs_and_skips_temporaries(tmp_path):
    frames = RawFrames(tmp_path / "frames")
    assert frames.frame_ids == []
    rng = np.random.default_rng(2)
    for frame_id in ("b", "a"):
        frames.save(frame_id, pair(rng))
    (tmp_path / "frames" / ".c.123.npz").write_bytes(b"half written")
    assert frames.frame_ids == ["a", "b"]


def test_import_of_an_original_file_converts_bgr_and_keys(tmp_path):
    rng = np.random.default_rng(3)
    source = pair(rng)
    np.savez(tmp_path / "0042.npz", rs_rgb=source.lq_rgb[..., ::-1], rs_depth=source.lq_depth.astype(np.uint16),
             zv_rgb=source.hq_rgb[..., ::-1], zv_depth=source.hq_depth, mask=np.ones((6, 8), bool))
    assert main(["import", str(tmp_path / "0042.npz"), "--out", str(tmp_path / "raw")]) == 0
    imported = RawFrames(tmp_path / "raw")
    assert imported.frame_ids == ["0042"]
    loaded = imported.load("0042")
    np.testing.assert_array_equal(loaded.lq_rgb, source.lq_rgb)
    np.testing.assert_array_equal(loaded.hq_rgb, source.hq_rgb)
    np.testing.assert_array_equal(loaded.hq_depth, source.hq_depth)


def test_import_of_a_file_without_original_keys_fails_clearly(tmp_path):
    np.savez(tmp_path / "x.npz", rs_rgb=np.zeros((2, 2, 3), np.uint8))
    with pytest.raises(ValueError, match=r"x.npz: missing key\(s\) rs_depth, zv_rgb, zv_depth"):
        import_original([tmp_path], tmp_path / "raw")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no .npz files"):
        import_original([tmp_path / "empty"], tmp_path / "raw")
    with pytest.raises(ValueError, match="absent does not exist"):
        import_original([tmp_path / "absent"], tmp_path / "raw")
