"""End-to-end runs of the simulate and dataset pipelines in real Kedro sessions on a project copy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from kedro.framework.session import KedroSession

from depth_denoise.frames import FrameStore, RawFrames
from depth_denoise.geometry import Camera, DepthStream, overlap_box
from tests.helpers import NOISE_FREE, TINY, bootstrap, run


def aligned(project: Path) -> FrameStore:
    return FrameStore(project / "data" / "02_aligned" / "frames.zarr")


@pytest.mark.slow(seconds=10)
def test_simulate_then_dataset_aligns_hq_onto_lq(project):
    # at 480x270 a pixel spans ~2 mm of slanted table: resampling error stays below 1 mm
    simulate = {**TINY, **NOISE_FREE, "resolution_scale": 0.25, "num_calibration_frames": 3}
    run(project, "__default__", {"simulate": simulate, "dataset": {"workers": 1, "mask_overlays": 4}},
        to_outputs=["mask_overlays", "ground_truth"])
    calibration = json.loads((project / "data" / "02_aligned" / "extrinsic.json").read_text())
    assert calibration["method"] == "board_pose" and calibration["num_frames"] == 3
    assert (project / "data" / "08_reporting" / "calibration_residuals.png").stat().st_size > 0
    masked = FrameStore(project / "data" / "03_masked" / "frames.zarr")
    assert masked.frame_ids == ["00000", "00001", "00002"] and masked.has_mask
    assert sorted(p.name for p in (project / "data" / "08_reporting" / "masks").iterdir()) == [
        "00000.png", "00001.png", "00002.png"]
    for index in range(3):
        truth = np.load(project / "data" / "01_raw" / "ground_truth" / f"{index:05d}.npz")["mask"]
        mask = masked[index].mask
        assert (mask & truth).sum() / (mask | truth).sum() > 0.5  # the objects, roughly
    recorded = yaml.safe_load((project / "data" / "01_raw" / "rig.yml").read_text())
    store = aligned(project)
    assert store.frame_ids == ["00000", "00001", "00002"]
    assert store.lq_camera == Camera.from_dict(recorded["lq"])
    # the D435's depth before its registration travels with the frames, with its stream
    assert masked.lq_depth == store.lq_depth == DepthStream.from_dict(recorded["lq_depth"], "rig.yml")
    native = masked[0].lq_depth_native
    assert native.shape == masked.lq_depth.camera.shape and np.isfinite(native).mean() > 0.5
    np.testing.assert_array_equal(masked.lq_depth.registered(native, masked.lq_camera), masked[0].lq_depth)
    errors = []
    for frame in store:
        both = np.isfinite(frame.lq_depth) & np.isfinite(frame.hq_depth)
        assert both.mean() > 0.1  # the HQ view covers a good part of the LQ image
        errors.append(np.abs(frame.lq_depth[both] - frame.hq_depth[both]))
    errors = np.concatenate(errors)
    # noise-free views of one scene agree through the extrinsic, but where one camera sees a
    # surface the other does not (occlusion edges, background seen through gaps)
    assert np.median(errors) < 1.5  # 1 mm depth units and 1/32 px disparity steps remain
    assert np.mean(errors < 5.0) > 0.85


@pytest.mark.slow(seconds=5)
def test_simulate_writes_the_data_contract_and_workers_do_not_change_the_bytes(project, tiny_raw):
    run(project, "simulate", {"simulate": {**TINY, "workers": 2, "num_calibration_frames": 1}})
    raw = project / "data" / "01_raw"
    parallel = {path.name: dict(np.load(path)) for path in sorted((raw / "frames").glob("*.npz"))}
    assert sorted(parallel) == ["00000.npz", "00001.npz", "00002.npz"]
    assert sorted(p.name for p in (raw / "calibration").glob("*.npz")) == ["calib_000.npz"]
    truth = dict(np.load(raw / "ground_truth" / "00000.npz"))
    assert truth["lq_depth"].shape == truth["mask"].shape == truth["object_ids"].shape == (108, 192)
    assert truth["mask"].dtype == bool and len(truth["object_names"]) >= 1
    true_extrinsic = json.loads((raw / "ground_truth" / "extrinsic.json").read_text())["T_lq_from_hq"]
    np.testing.assert_allclose(true_extrinsic, yaml.safe_load((project / "conf" / "base" / "parameters_rig.yml")
                                                              .read_text())["rig"]["extrinsic"])
    for name, arrays in parallel.items():  # the session's simulation: the same parameters, one worker
        again = np.load(tiny_raw / "frames" / name)
        for key, values in arrays.items():
            np.testing.assert_array_equal(values, again[key])


@pytest.mark.slow(seconds=5)
def test_split_and_augmentation_keep_val_and_test_out_of_training(small_project):
    project = small_project  # 6 frames
    params = {"dataset": {"workers": 1, "augment": {"num_augmentations": 2}, "split": {"fractions": [0.5, 0.17, 0.33]}}}
    run(project, "dataset", params)
    split = json.loads((project / "data" / "05_model_input" / "split.json").read_text())
    assert (len(split["train"]), len(split["val"]), len(split["test"])) == (3, 1, 2)
    store = FrameStore(project / "data" / "04_augmented" / "frames.zarr")
    sources = {frame_id.split("_aug")[0] for frame_id in store.frame_ids}
    assert sources == set(split["train"]) and len(store) == 3 * 3
    assert not sources & (set(split["val"]) | set(split["test"]))
    assert f"{split['train'][0]}_aug2" in store.frame_ids
    masked = FrameStore(project / "data" / "03_masked" / "frames.zarr")  # each records what it was made from
    assert masked.made_from["aligned_store"] == aligned(project).store_id == aligned(project).attrs["store_id"]
    assert split["masked_store"] == masked.store_id and store.made_from["masked_store"] == masked.store_id
    assert aligned(project).made_from["extrinsic"] == aligned(project).extrinsic.tolist()
    assert sorted(p.name for p in (project / "data" / "08_reporting" / "augmentation").iterdir())
    first = {key: values for key, values in store[1].arrays().items()}
    params["dataset"]["workers"] = 2
    run(project, "dataset", params, nodes=["augment"])  # the same seed, two workers
    again = FrameStore(project / "data" / "04_augmented" / "frames.zarr")
    for key, values in first.items():
        np.testing.assert_array_equal(values, getattr(again[1], key))


def test_calibration_result_is_used_over_the_rig_parameter(project, rig_params):
    run(project, "simulate", {"simulate": {**TINY, **NOISE_FREE}})
    moved = np.array(rig_params["extrinsic"])
    moved[0, 3] += 0.05  # 5 cm off
    (project / "data" / "02_aligned" / "extrinsic.json").write_text(json.dumps({"T_lq_from_hq": moved.tolist()}))
    run(project, "dataset", {"dataset": {"workers": 1}}, nodes=["align"])
    store = aligned(project)
    np.testing.assert_allclose(store.extrinsic, moved)
    frame = store[0]
    both = np.isfinite(frame.lq_depth) & np.isfinite(frame.hq_depth)
    assert np.mean(np.abs(frame.lq_depth[both] - frame.hq_depth[both]) > 5.0) > 0.05  # misaligned now


def test_overlap_mode_crops_and_parallel_workers_give_the_same_store(tiny_project, rig_params):
    overlap = {"output": "overlap", "overlap_depth_range_m": [0.5, 1.0]}
    run(tiny_project, "dataset", {"dataset": {"workers": 2, "align": overlap}}, to_outputs=["aligned_frames"])
    parallel = aligned(tiny_project)
    recorded = yaml.safe_load((tiny_project / "data" / "01_raw" / "rig.yml").read_text())
    lq, hq = Camera.from_dict(recorded["lq"]), Camera.from_dict(recorded["hq"])
    box = overlap_box(hq, lq, np.array(rig_params["extrinsic"]), (0.5, 1.0))
    assert parallel.lq_camera == lq.cropped(box)
    first = parallel[0]
    run(tiny_project, "dataset", {"dataset": {"workers": 1, "align": overlap}}, to_outputs=["aligned_frames"])
    serial = aligned(tiny_project)[0]
    for key, values in first.arrays().items():
        np.testing.assert_array_equal(values, getattr(serial, key))
    raw = RawFrames(tiny_project / "data" / "01_raw" / "frames").load("00000")
    u0, v0, width, height = box
    np.testing.assert_array_equal(first.lq_rgb, raw.lq_rgb[v0 : v0 + height, u0 : u0 + width])


def test_without_calibration_captures_the_rig_extrinsic_is_passed_on(tiny_project, rig_params, caplog):
    run(tiny_project, "dataset", {"dataset": {"workers": 1}}, to_outputs=["aligned_frames"])
    calibration = json.loads((tiny_project / "data" / "02_aligned" / "extrinsic.json").read_text())
    assert calibration["method"] == "rig.extrinsic" and calibration["num_frames"] == 0
    np.testing.assert_allclose(calibration["T_lq_from_hq"], rig_params["extrinsic"])
    assert "No calibration captures" in caplog.text
    np.testing.assert_allclose(aligned(tiny_project).extrinsic, rig_params["extrinsic"])


def test_no_raw_frames_is_a_clear_error(project):
    with pytest.raises(ValueError, match=r"01_raw/frames: no raw frame pairs"):
        run(project, "dataset")


@pytest.mark.parametrize(("params", "message"), [
    ({"rig": {"extrinsic": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]}},
     "parameter rig.extrinsic rotation is not orthonormal"),
    ({"rig": {"lq": {"fx": float("nan")}}}, "rig.lq: camera fx must be a finite number"),
    ({"dataset": {"align": {"output": "cropped"}}}, "dataset.align.output must be one of"),
    ({"dataset": {"workers": 0}}, "dataset.workers must be an integer >= 1 or null, got 0"),
])
def test_bad_parameters_name_the_parameter(tiny_project, params, message):
    (tiny_project / "data" / "01_raw" / "rig.yml").unlink()  # cameras come from the parameters
    with pytest.raises(Exception, match=message):
        run(tiny_project, "dataset", params)


def test_frames_that_disagree_with_the_rig_name_the_file(tiny_project):
    (tiny_project / "data" / "01_raw" / "rig.yml").unlink()  # full-size rig parameters, tiny frames
    with pytest.raises(Exception, match=r"00000.npz: lq_rgb is 192x108 but rig.lq is 1920x1080"):
        run(tiny_project, "dataset", {"dataset": {"workers": 1}})
    assert not (tiny_project / "data" / "02_aligned" / "frames.zarr").exists()


def test_a_frame_without_the_native_depth_the_rig_records_names_the_file(tiny_project):
    path = tiny_project / "data" / "01_raw" / "frames" / "00001.npz"
    arrays = dict(np.load(path))
    np.savez(path, **{key: values for key, values in arrays.items() if key != "lq_depth_native"})
    with pytest.raises(Exception, match=r"00001.npz: no lq_depth_native, but the rig records the LQ depth stream"):
        run(tiny_project, "dataset", {"dataset": {"workers": 1}})
    assert not (tiny_project / "data" / "02_aligned" / "frames.zarr").exists()


@pytest.mark.slow(seconds=5)
def test_kedro_command_line_runs_the_pipelines(tiny_project):
    """`kedro run` itself, as a user types it (the README's `--to-outputs=aligned_frames`), on the
    session's simulation."""
    kedro = Path(sys.executable).with_name("kedro")
    env = {**os.environ, "KEDRO_DISABLE_TELEMETRY": "true"}
    result = subprocess.run([str(kedro), "run", "--pipeline", "dataset", "--params", "dataset.workers=1",
                             "--to-outputs", "aligned_frames"], cwd=tiny_project, env=env, capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert aligned(tiny_project).frame_ids == ["00000", "00001", "00002"]
    assert "tool.kedro_telemetry" not in (tiny_project / "pyproject.toml").read_text()


def test_the_paper_environment_overrides_single_parameters(project):
    bootstrap()
    with KedroSession.create(project_path=project, env="paper") as session:
        params = session.load_context().params
    assert params["simulate"]["num_frames"] == 1024 and params["simulate"]["resolution_scale"] == 1.0
    assert params["simulate"]["active_stereo"]["baseline_m"] == 0.05  # kept from conf/base
    assert params["dataset"]["augment"]["num_augmentations"] == 50 and "mask" in params["dataset"]
    assert params["dataset"]["augment"]["context_px"] is None  # whole frames move, as in the paper
    assert params["dataset"]["augment"]["max_rotation_deg"] == 5.0  # the rest of the section kept
    assert params["train"]["model"]["channels"] == 32 and params["train"]["model"]["loss"] == "l1"
