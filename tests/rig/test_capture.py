"""Capture: the RealSense adapter on librealsense's own playback of frames recorded from a
software device, the Zivid conversion on arrays shaped as the SDK's copy_data gives them, and
the session writing pairs, previews and rig.yml."""

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyrealsense2 as rs
import pytest
import yaml

from depth_denoise.frames import RawFrames
from depth_denoise.geometry import Camera
from depth_denoise.rig.capture import CaptureError, capture_pairs, next_ids
from depth_denoise.rig.device import Shot
from depth_denoise.rig.realsense import RealSenseCamera, intrinsics_of
from depth_denoise.rig.zivid import ZividCamera, point_cloud_rgbd
from tests.helpers import lq_png_pair, run, trained_project

DEPTH_SIZE, COLOR_SIZE = (1280, 720), (1920, 1080)
COLOR_INTRINSICS = {"fx": 1377.5, "fy": 1375.75, "cx": 960.0, "cy": 540.0}  # float32-exact


def _stream(kind, uid, size, fmt, bpp, intrinsics) -> rs.video_stream:
    s = rs.video_stream()
    s.type, s.index, s.uid, s.width, s.height, s.fps, s.bpp, s.fmt = kind, 0, uid, *size, 30, bpp, fmt
    s.intrinsics = intrinsics
    return s


def record(path: Path, depth_mm: np.ndarray, color: np.ndarray, frames: int) -> Path:
    """A D435-like software device (depth 1280x720 z16 in 1 mm units, color 1920x1080 rgb8, the
    same field of view and centre) recorded by librealsense itself for `frames` frames."""
    device = rs.software_device()
    depth_sensor, color_sensor = device.add_sensor("Stereo Module"), device.add_sensor("RGB Camera")
    scale = DEPTH_SIZE[0] / COLOR_SIZE[0]
    color_camera = Camera(*COLOR_SIZE, **COLOR_INTRINSICS)
    depth_profile = depth_sensor.add_video_stream(_stream(rs.stream.depth, 0, DEPTH_SIZE, rs.format.z16, 2,
                                                          intrinsics_of(color_camera.scaled(scale))))
    color_profile = color_sensor.add_video_stream(_stream(rs.stream.color, 1, COLOR_SIZE, rs.format.rgb8, 3,
                                                          intrinsics_of(color_camera)))
    depth_sensor.add_read_only_option(rs.option.depth_units, 0.001)
    identity = rs.extrinsics()
    identity.rotation, identity.translation = [1, 0, 0, 0, 1, 0, 0, 0, 1], [0, 0, 0]
    depth_profile.register_extrinsics_to(color_profile, identity)
    device.register_info(rs.camera_info.name, "Intel RealSense D435 (software device)")
    device.register_info(rs.camera_info.serial_number, "0001")
    recorder = rs.recorder(str(path), device)
    sensors = recorder.query_sensors()
    for sensor, profile in zip(sensors, (depth_profile, color_profile), strict=True):
        sensor.open(profile)
        sensor.start(lambda frame: None)
    z16 = np.ascontiguousarray(np.nan_to_num(depth_mm).astype(np.uint16))
    for number in range(1, frames + 1):
        shots = ((depth_sensor, z16, 2, depth_profile), (color_sensor, color, 3, color_profile))
        for sensor, pixels, bpp, profile in shots:
            frame = rs.software_video_frame()
            frame.pixels, frame.bpp, frame.stride = pixels, bpp, bpp * pixels.shape[1]
            frame.timestamp, frame.frame_number = number * 1000 / 30, number
            frame.domain, frame.profile = rs.timestamp_domain.hardware_clock, profile.as_video_stream_profile()
            if sensor is depth_sensor:
                frame.depth_units = 0.001
            sensor.on_video_frame(frame)
    for sensor in sensors:
        sensor.stop()
        sensor.close()
    del recorder, sensors
    return path


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    depth = np.full(DEPTH_SIZE[::-1], 800.0, dtype=np.float32)
    depth[:, : DEPTH_SIZE[0] // 2] = 0.0  # the left half has no depth
    color = np.zeros((*COLOR_SIZE[::-1], 3), dtype=np.uint8)
    color[..., 0] = np.arange(COLOR_SIZE[0]) % 256
    color[..., 2] = 200
    return record(tmp_path_factory.mktemp("rs") / "d435.db3", depth, color, frames=10), color


class FakeZivid:
    """Stands in for the Zivid camera (hardware and SDK that cannot be here)."""

    def __init__(self) -> None:
        self.camera = self.depth_stream = None

    def open(self) -> None:
        pass

    def capture(self):
        self.camera = Camera(width=64, height=40, fx=90.0, fy=90.0, cx=32.0, cy=20.0)
        depth = np.full((40, 64), 790.0, dtype=np.float32)
        depth[0, 0] = np.nan
        return Shot(np.full((40, 64, 3), 50, dtype=np.uint8), depth)

    def close(self) -> None:
        pass


def test_realsense_frames_travel_through_the_adapter_into_a_valid_pair(recording, tmp_path):
    path, color = recording
    lq = RealSenseCamera(playback=path, warmup_frames=1)
    lq.open()
    try:
        assert lq.camera == Camera(width=1920, height=1080, **COLOR_INTRINSICS)
        prompts = []
        ids = capture_pairs(lq, FakeZivid(), tmp_path / "frames", 2, wait=prompts.append)
    finally:
        lq.close()
    assert ids == ["00000", "00001"] and len(prompts) == 2 and "Enter" in prompts[0]
    pair = RawFrames(tmp_path / "frames").load("00001")
    assert pair.lq_rgb.shape == (1080, 1920, 3) and pair.lq_depth.shape == (1080, 1920)
    np.testing.assert_array_equal(pair.lq_rgb, color)
    right = pair.lq_depth[100:1000, 1000:1900]  # aligned to color: still the 800 mm plane, in mm
    assert np.nanmedian(right) == pytest.approx(800.0, abs=1.0) and np.isfinite(right).mean() > 0.99
    assert np.isnan(pair.lq_depth[100:1000, 20:900]).all()  # no depth stays missing
    assert np.isnan(pair.hq_depth[0, 0]) and pair.hq_depth[5, 5] == 790.0
    native = pair.lq_depth_native  # the depth stream's own frame, before the SDK aligned it
    assert native.shape == DEPTH_SIZE[::-1] and np.isnan(native[:, :600]).all() and (native[:, 700:] == 800.0).all()
    rig = yaml.safe_load((tmp_path / "rig.yml").read_text())
    assert rig["lq"] == {"width": 1920, "height": 1080, **COLOR_INTRINSICS} and rig["hq"]["width"] == 64
    depth_camera = Camera(*COLOR_SIZE, **COLOR_INTRINSICS).scaled(DEPTH_SIZE[0] / COLOR_SIZE[0])
    assert rig["lq_depth"]["camera"] == pytest.approx(depth_camera.to_dict(), rel=1e-6)  # float32 in librealsense
    assert rig["lq_depth"]["T_color_from_depth"] == np.eye(4).tolist()
    assert (tmp_path / "frames" / "previews" / "00000.png").stat().st_size > 0


def test_a_camera_lost_midway_keeps_the_pairs_taken_and_no_partial_file(recording, tmp_path):
    """The recording ends after 10 frames (5 shots of 2): the camera is lost midway. How many
    frame sets reach the pipeline before it ends depends on the machine's load (playback may
    drop some), so the test holds the kept pairs to what the error reports."""
    lq = RealSenseCamera(playback=recording[0], warmup_frames=1, timeout_ms=3000)
    lq.open()
    try:
        with pytest.raises(CaptureError, match=r"RealSense camera lost.*\((\d) pair\(s\) kept in") as lost:
            capture_pairs(lq, FakeZivid(), tmp_path / "frames", 8, wait=lambda prompt: None)
    finally:
        lq.close()
    kept = int(re.search(r"\((\d) pair", str(lost.value)).group(1))
    assert 1 <= kept <= 5
    assert RawFrames(tmp_path / "frames").frame_ids == [f"{k:05d}" for k in range(kept)]
    hidden = [p.name for p in (tmp_path / "frames").iterdir() if p.name.startswith(".")]
    assert hidden == [".written_by"] and (tmp_path / "frames" / ".written_by").read_text() == "capture\n"


def test_a_recording_ends_with_its_last_frame_not_after_the_timeout(recording):
    """`stream` of a recording stops once its playback has stopped. Its `timeout_ms` here is an
    hour: a stream that waited for it would still run when the test gives up (after 2 min)."""
    import threading

    lq = RealSenseCamera(playback=recording[0], timeout_ms=3_600_000)
    lq.open()
    frames: list = []
    ended = threading.Event()
    threading.Thread(target=lambda: (frames.extend(lq.stream()), ended.set()), daemon=True).start()
    assert ended.wait(120), "the stream still waits after the recording's last frame"  # (left to its thread)
    lq.close()
    assert 1 <= len(frames) <= 10 and frames[0][1].shape == recording[1].shape[:2]


def test_a_new_session_adds_after_the_existing_ids_and_refuses_other_cameras(tmp_path):
    assert next_ids(tmp_path / "none", 2, calibration=True) == ["calib_000", "calib_001"]
    capture_pairs(FakeZivid(), FakeZivid(), tmp_path / "frames", 2, wait=lambda prompt: None)
    assert next_ids(tmp_path / "frames", 1, calibration=False) == ["00002"]
    (tmp_path / "rig.yml").write_text(yaml.safe_dump({"lq": {"width": 1}, "hq": {"width": 1}}))
    with pytest.raises(CaptureError, match="holds other cameras than the connected ones"):
        capture_pairs(FakeZivid(), FakeZivid(), tmp_path / "frames", 1, wait=lambda prompt: None)
    assert RawFrames(tmp_path / "frames").frame_ids == ["00000", "00001"]


def test_zivid_point_clouds_become_rgb_and_depth_in_mm():
    class PointCloud:  # returns arrays as the SDK's PointCloud.copy_data does
        def copy_data(self, kind):
            if kind == "xyz":
                xyz = np.zeros((4, 5, 3), dtype=np.float32)
                xyz[..., 2] = 700.0
                xyz[1, 2] = np.nan
                return xyz
            assert kind == "rgba"
            rgba = np.zeros((4, 5, 4), dtype=np.uint8)
            rgba[..., 0], rgba[..., 3] = 255, 255
            return rgba

    rgb, depth = point_cloud_rgbd(PointCloud())
    assert rgb.shape == (4, 5, 3) and rgb.dtype == np.uint8 and (rgb[..., 0] == 255).all() and (rgb[..., 1:] == 0).all()
    assert depth.dtype == np.float32 and np.isnan(depth[1, 2]) and np.nansum(depth) == 700.0 * 19


def test_without_the_zivid_sdk_the_message_says_how_to_install_it():
    with pytest.raises(CaptureError, match=r"zivid package and the Zivid SDK.*pip install -e '\.\[zivid\]'"):
        ZividCamera().open()


def test_the_capture_command_without_cameras_lists_the_devices_found(tmp_path):
    command = Path(sys.executable).with_name("depth-denoise")
    result = subprocess.run([str(command), "capture", "--frames", "2", "--out", str(tmp_path / "frames")],
                            capture_output=True, text=True, timeout=120, env={**os.environ}, stdin=subprocess.DEVNULL)
    assert result.returncode == 2
    assert "no RealSense camera connected (devices found: none)" in result.stderr
    assert not (tmp_path / "frames").exists()


def test_captured_pairs_and_rig_yml_run_through_the_dataset_pipeline_unchanged(recording, project):
    from depth_denoise.frames import FrameStore

    lq = RealSenseCamera(playback=recording[0], warmup_frames=1)
    lq.open()
    try:
        capture_pairs(lq, FakeZivid(), project / "data" / "01_raw" / "frames", 1, wait=lambda prompt: None)
    finally:
        lq.close()
    run(project, "dataset", {"dataset": {"workers": 1}}, to_outputs=["aligned_frames"])
    store = FrameStore(project / "data" / "02_aligned" / "frames.zarr")
    assert store.frame_ids == ["00000"] and store.lq_camera == lq.camera  # rig.yml over parameters_rig.yml


@pytest.mark.slow(seconds=5)
def test_predict_denoises_a_recording_and_png_pairs_and_live_reports_the_frame_rate(recording, project, tmp_path,
                                                                                   monkeypatch, capsys):
    from depth_denoise.commands import main

    path, color = recording
    trained_project(project)
    monkeypatch.chdir(project)  # in this process: the installed command is tested by the capture test's
    assert main(["predict", str(path), "--out", str(tmp_path / "out")]) == 0
    written = sorted(p.name for p in (tmp_path / "out").glob("*.npz"))
    assert len(written) >= 5 and all(name.startswith("d435_") for name in written)  # playback may drop a few sets
    denoised = np.load(tmp_path / "out" / written[0])
    assert denoised["depth"].shape == color.shape[:2]
    assert np.isnan(denoised["depth"][:, :100]).all() and np.nanmedian(denoised["depth"]) == pytest.approx(800, abs=2)

    pairs = tmp_path / "pairs"
    lq_png_pair(pairs, "x")
    capsys.readouterr()
    with pytest.raises(SystemExit) as wrong:
        main(["predict", str(pairs), "--out", str(tmp_path / "pairs_out")])
    stderr = capsys.readouterr().err
    assert wrong.value.code == 1 and "Traceback" not in stderr  # the frame failed, none was written
    assert "x: the frame is 40x30 but the LQ camera" in stderr and not (tmp_path / "pairs_out").exists()

    assert main(["live", "--playback", str(path), "--frames", "3", "--save", str(tmp_path / "live")]) == 0
    stdout = capsys.readouterr().out
    assert "frame 3:" in stdout and "frames/s" in stdout
    assert len(list((tmp_path / "live").glob("*.png"))) == 3


def test_predict_without_a_trained_model_says_how_to_make_one(project, tmp_path, monkeypatch, capsys):
    from depth_denoise.commands import main

    monkeypatch.chdir(project)
    with pytest.raises(SystemExit) as result:
        main(["predict", str(tmp_path), "--out", str(tmp_path / "out")])
    assert result.value.code == 2
    assert "model.json does not exist: `kedro run --pipeline=train` makes it" in capsys.readouterr().err
