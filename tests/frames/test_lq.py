"""LQ-only frames for `predict`: .npz or PNG pairs read and checked, denoised frames written."""

import cv2
import numpy as np
import pytest

from depth_denoise.errors import InputError
from depth_denoise.frames.lq import DenoisedStream, LqFrames, write_denoised


def test_npz_and_png_pairs_read_alike(tmp_path):
    rgb = np.random.default_rng(0).integers(0, 256, (6, 8, 3), dtype=np.uint8)
    depth = np.full((6, 8), 812, np.uint16)
    depth[0, 0] = 0
    np.savez(tmp_path / "a.npz", lq_rgb=rgb, lq_depth=depth)
    cv2.imwrite(str(tmp_path / "b_color.png"), rgb[..., ::-1])
    cv2.imwrite(str(tmp_path / "b_depth.png"), depth)
    frames = LqFrames(tmp_path)
    assert frames.frame_ids == ["a", "b"]
    for frame_id in frames.frame_ids:
        got_rgb, got_depth = frames.load(frame_id)
        np.testing.assert_array_equal(got_rgb, rgb)  # PNGs are BGR on disk, RGB here
        assert np.isnan(got_depth[0, 0]) and got_depth[1, 1] == 812.0


def test_a_depth_png_that_is_not_16_bit_is_refused_naming_it(tmp_path):
    cv2.imwrite(str(tmp_path / "c_color.png"), np.zeros((6, 8, 3), np.uint8))
    cv2.imwrite(str(tmp_path / "c_depth.png"), np.full((6, 8), 200, np.uint8))
    with pytest.raises(InputError, match="c_depth.png: depth PNGs must be single-channel 16-bit millimetres"):
        LqFrames(tmp_path).load("c")
    (tmp_path / "c_depth.png").unlink()
    with pytest.raises(InputError, match="c_color.png: no c_depth.png beside it"):
        LqFrames(tmp_path).load("c")


def test_denoised_frames_are_written_as_npz_and_16_bit_png(tmp_path):
    depth = np.full((6, 8), 800.4, np.float32)
    depth[2, 3] = np.nan
    mask = np.zeros((6, 8), bool)
    write_denoised(tmp_path / "out", DenoisedStream(iter([("a", depth, mask)]), 1))
    saved = np.load(tmp_path / "out" / "a.npz")
    np.testing.assert_array_equal(saved["depth"], depth)
    png = cv2.imread(str(tmp_path / "out" / "a.png"), cv2.IMREAD_UNCHANGED)
    assert png.dtype == np.uint16 and png[0, 0] == 800 and png[2, 3] == 0
