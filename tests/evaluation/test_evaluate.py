"""The ground truth is found for the frames' (possibly cropped) view, or left out for real data."""

import numpy as np
import pytest

from depth_denoise.evaluation.score import ground_truth_views
from depth_denoise.files import save_npz_atomic
from depth_denoise.frames import NpzFolder
from depth_denoise.geometry import Camera

FULL = Camera(width=12, height=10, fx=10.0, fy=10.0, cx=6.0, cy=5.0)


def test_the_ground_truth_is_cropped_like_the_frames_and_absent_for_real_captures(tmp_path):
    depth = np.arange(120, dtype=np.float32).reshape(10, 12)
    mask = depth > 60
    save_npz_atomic(tmp_path / "00001.npz", {"lq_depth": depth, "mask": mask})
    truth = NpzFolder(tmp_path)
    cropped = FULL.cropped((2, 3, 8, 6))
    cropped_depth, cropped_mask = ground_truth_views(truth, ["00001"], FULL, cropped)("00001")
    np.testing.assert_array_equal(cropped_depth, depth[3:9, 2:10])
    np.testing.assert_array_equal(cropped_mask, mask[3:9, 2:10])
    np.testing.assert_array_equal(ground_truth_views(truth, ["00001"], FULL, FULL)("00001")[0], depth)
    assert ground_truth_views(truth, ["00001", "00002"], FULL, FULL) is None  # frames it does not cover
    assert ground_truth_views(NpzFolder(tmp_path / "none"), ["00001"], None, FULL) is None
    with pytest.raises(ValueError, match="does not hold the"):
        ground_truth_views(truth, ["00001"], FULL, FULL.cropped((2, 3, 8, 6)).scaled(2.0))("00001")
