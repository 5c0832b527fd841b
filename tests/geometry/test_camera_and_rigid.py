import numpy as np
import pytest

from depth_denoise.geometry import Camera, validate_extrinsic

D435 = {"width": 1920, "height": 1080, "fx": 1377.64, "fy": 1375.72, "cx": 936.48, "cy": 537.49}


def test_scaled_camera_keeps_pixel_centres_consistent():
    camera = Camera.from_dict(D435)
    half = camera.scaled(0.5)
    assert (half.width, half.height, half.fx) == (960, 540, 1377.64 / 2)
    # the principal point keeps its place in the image when pixel centres are at integers
    assert (half.cx + 0.5) / half.width == pytest.approx((camera.cx + 0.5) / camera.width)


def test_cropped_camera_shifts_the_principal_point():
    cropped = Camera.from_dict(D435).cropped((100, 50, 640, 480))
    assert (cropped.width, cropped.height, cropped.cx, cropped.cy) == (640, 480, 836.48, 487.49)
    with pytest.raises(ValueError, match="does not lie inside"):
        Camera.from_dict(D435).cropped((1800, 0, 640, 480))


@pytest.mark.parametrize(("key", "value", "message"), [
    ("fx", float("nan"), "rig.lq: camera fx must be a finite number"),
    ("fy", float("inf"), "rig.lq: camera fy must be a finite number"),
    ("width", 0, "rig.lq: camera width must be positive"),
    ("fx", -5.0, "rig.lq: camera fx must be positive"),
    ("cx", "a", "rig.lq: camera cx must be a finite number"),
])
def test_bad_intrinsics_name_the_parameter(key, value, message):
    with pytest.raises(ValueError, match=message):
        Camera.from_dict({**D435, key: value}, "rig.lq")


def test_missing_intrinsic_is_named():
    with pytest.raises(ValueError, match="rig.hq is missing cy"):
        Camera.from_dict({k: v for k, v in D435.items() if k != "cy"}, "rig.hq")


def test_valid_extrinsic_passes(extrinsic):
    np.testing.assert_array_equal(validate_extrinsic(extrinsic.tolist()), extrinsic)


def test_bad_extrinsics_are_rejected(extrinsic):
    reflection = extrinsic.copy()
    reflection[:3, 0] *= -1
    scaled = extrinsic.copy()
    scaled[:3, :3] *= 1.01
    nonfinite = extrinsic.copy()
    nonfinite[0, 3] = np.nan
    bottom = extrinsic.copy()
    bottom[3, 0] = 0.5
    cases = [
        (reflection, "determinant -1"),
        (scaled, "not orthonormal"),
        (nonfinite, "non-finite"),
        (bottom, "last row"),
        (np.eye(3), "4x4"),
    ]
    for matrix, message in cases:
        with pytest.raises(ValueError, match=f"rig.extrinsic.*{message}"):
            validate_extrinsic(matrix, "rig.extrinsic")
