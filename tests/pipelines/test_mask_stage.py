import logging

import numpy as np

from depth_denoise.frames import FrameStore, FrameStream, write_frame_store
from depth_denoise.pipelines.dataset.nodes import mask_frames, mask_overlays
from tests.helpers import parameters
from tests.scenes import CAMERA, render, sphere


def test_a_frame_without_objects_is_flagged_not_fatal(tmp_path, caplog):
    with_object, _ = render([sphere(0.04, (0.0, 0.0, 0.04))])
    without, _ = render([])
    stream = FrameStream(["a", "b"], CAMERA, np.eye(4), iter([with_object, without]))
    write_frame_store(tmp_path / "aligned.zarr", stream)
    mask = parameters("dataset")["mask"]
    with caplog.at_level(logging.WARNING):
        write_frame_store(tmp_path / "masked.zarr", mask_frames(FrameStore(tmp_path / "aligned.zarr"), mask,
                                                                parameters("dataset")["lq_mask"], 2, None))
    masked = FrameStore(tmp_path / "masked.zarr")
    assert masked.has_mask and masked.attrs["empty_frames"] == ["b"]
    assert masked[0].mask.any() and not masked[1].mask.any()
    np.testing.assert_array_equal(masked[0].hq_depth, with_object.hq_depth)  # the frame itself unchanged
    assert "Frame b: no object found" in caplog.text
    figures = mask_overlays(masked, 1)
    assert list(figures) == ["a"] and figures["a"].axes
