"""#17's guarantees, each on small data: nothing lost, nothing silently wrong."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from kedro.pipeline import node

from depth_denoise.errors import InputError, StageInputError
from depth_denoise.files import NpzStream, atomic_file, write_npz_folder
from depth_denoise.frames import Frame, FrameStore, FrameStream, RawPair, load_raw_pair, save_raw_pair
from depth_denoise.frames.raw import check_depth_range
from depth_denoise.geometry import Camera
from depth_denoise.hooks import ErrorHooks, with_rerun
from depth_denoise.locks import DataLock, remove_stale_partials
from depth_denoise.masking import LqMaskParams, MaskParams, mask_store
from depth_denoise.model.network import load_network
from depth_denoise.model.params import TrainParams
from depth_denoise.parallel import Parallel
from depth_denoise.rig.configuration import rig_extrinsic
from depth_denoise.rig.simulated import SimulatedRig
from tests.helpers import TINY, one_line_user_error, parameters, run

CAMERA = Camera(width=8, height=6, fx=5.0, fy=5.0, cx=4.0, cy=3.0)
KEDRO = Path(sys.executable).parent / "kedro"


def frame(depth: float = 800.0, mask: bool | None = None) -> Frame:
    values = np.full(CAMERA.shape, depth, np.float32)
    return Frame(lq_rgb=np.zeros((*CAMERA.shape, 3), np.uint8), lq_depth=values, hq_rgb=np.zeros((*CAMERA.shape, 3),
                 np.uint8), hq_depth=values.copy(), mask=None if mask is None else np.full(CAMERA.shape, mask))


def kedro(project: Path, *args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "KEDRO_DISABLE_TELEMETRY": "true", "PYTHONPATH": str(project / "src")}
    return subprocess.run([str(KEDRO), "run", *args], cwd=project, capture_output=True, text=True, timeout=timeout,
                          env=env, stdin=subprocess.DEVNULL)


# --- 1. one writer at a time ------------------------------------------------------------------

def test_a_second_run_stops_at_once_naming_the_run_that_holds_data(project):
    """This process holds the lock as another run would (`flock` locks an open file, so a second
    open of it here is refused as another process's is); `kedro run` prints the error `user_error`
    finds as one line (test_a_user_error_prints_as_one_line_with_the_node)."""
    lock = DataLock(project / "data")
    lock.acquire("kedro run --pipeline=dataset")
    try:
        with pytest.raises(Exception) as raised:
            run(project, "simulate", {"simulate": {"num_frames": 1}})
    finally:
        lock.release()
    assert f"is being written by pid {os.getpid()} (kedro run --pipeline=dataset)" in one_line_user_error(raised)
    assert not list((project / "data" / "01_raw").iterdir())  # nothing written


def test_a_reader_notices_a_store_replaced_under_it(tmp_path):
    from depth_denoise.frames import write_frame_store

    path = tmp_path / "frames.zarr"
    write_frame_store(path, FrameStream(["a"], CAMERA, np.eye(4), iter([frame(800.0)])))
    reader = FrameStore(path)
    reader[0]
    write_frame_store(path, FrameStream(["a"], CAMERA, np.eye(4), iter([frame(900.0)])))
    with pytest.raises(InputError, match="replaced by another run while this one read it"):
        reader[0]


def test_stale_partials_are_removed_and_kept_stores_are_not(tmp_path):
    (tmp_path / "02_aligned" / ".frames.zarr.partial").mkdir(parents=True)
    (tmp_path / "02_aligned" / "frames.zarr").mkdir()
    assert [p.name for p in remove_stale_partials(tmp_path)] == [".frames.zarr.partial"]
    assert (tmp_path / "02_aligned" / "frames.zarr").is_dir()


# --- 2. provenance ----------------------------------------------------------------------------

def test_train_and_evaluate_refuse_inputs_made_from_another_split(tmp_path):
    from depth_denoise.frames import write_frame_store
    from depth_denoise.frames.provenance import split_digest
    from depth_denoise.model.training import train
    from depth_denoise.pipelines.evaluate.nodes import run_methods

    write_frame_store(tmp_path / "masked.zarr", FrameStream(["a", "b", "c"], CAMERA, np.eye(4),
                                                            iter([frame(mask=True)] * 3), with_mask=True))
    masked = FrameStore(tmp_path / "masked.zarr")
    old = {"train": ["a"], "val": ["b"], "test": ["c"], "masked_store": masked.store_id}
    new = {"train": ["c"], "val": ["b"], "test": ["a"], "masked_store": masked.store_id}
    write_frame_store(tmp_path / "augmented.zarr", FrameStream(["a"], CAMERA, np.eye(4), iter([frame(mask=True)]),
                                                               with_mask=True, made_from={"split": split_digest(old)}))
    params = TrainParams.from_params(parameters("train"))
    with pytest.raises(InputError, match=f"made from {split_digest(old)}, but the current one is {split_digest(new)}"):
        train(FrameStore(tmp_path / "augmented.zarr"), masked, new, params, tmp_path / "models")
    model = {"checkpoint": "best.ckpt", "image_scale": 0.5, "split": split_digest(old)}
    with pytest.raises(StageInputError, match="model.json against the split: made from") as stale:
        run_methods(masked, new, model, tmp_path, parameters("evaluate"))
    ErrorHooks().on_node_error(stale.value, node(lambda: None, None, "out", name="run_methods"))  # Kedro adds
    assert str(stale.value).endswith(f"the current one is {split_digest(new)}: rerun kedro run --pipeline=train")
    with pytest.raises(InputError, match="is not a file of"):
        run_methods(masked, old, {**model, "checkpoint": "../../elsewhere.ckpt"}, tmp_path,
                parameters("evaluate"))


# --- 3. implausible input ---------------------------------------------------------------------

def raw(lq_depth: np.ndarray) -> dict[str, np.ndarray]:
    rgb = np.zeros((*CAMERA.shape, 3), np.uint8)
    return {"lq_rgb": rgb, "lq_depth": lq_depth, "hq_rgb": rgb, "hq_depth": np.full(CAMERA.shape, 800.0)}


@pytest.mark.parametrize(("depth", "message"), [
    (np.full(CAMERA.shape, 200, np.uint8), "lq_depth is uint8: depth must be float or 16-bit"),
    (np.full(CAMERA.shape, -800.0), "lq_depth has negative depth"),
])
def test_implausible_raw_depth_is_refused_naming_the_file(tmp_path, depth, message):
    np.savez(tmp_path / "x.npz", **raw(depth))
    with pytest.raises(InputError, match=f"{tmp_path / 'x.npz'}: {message}"):
        load_raw_pair(tmp_path / "x.npz")


@pytest.mark.parametrize("depth_mm", [0.8, 800_000.0])  # metres, micrometres
def test_depth_in_the_wrong_unit_is_refused(depth_mm):
    pair = RawPair(**{k: (v.astype(np.float32) if v.dtype != np.uint8 else v)
                      for k, v in raw(np.full(CAMERA.shape, depth_mm)).items()})
    with pytest.raises(InputError, match=r"x.npz: lq_depth has median .* is it in metres or micrometres"):
        check_depth_range(pair, (0.1, 10.0), "x.npz")
    check_depth_range(RawPair(**{**pair.__dict__, "lq_depth": np.full(CAMERA.shape, 900.0, np.float32)}),
                      (0.1, 10.0), "x.npz")


def test_a_frame_without_lq_depth_is_flagged_and_left_out(tmp_path, caplog):
    from depth_denoise.frames import write_frame_store

    write_frame_store(tmp_path / "aligned.zarr", FrameStream(["good", "blank"], CAMERA, np.eye(4), iter(
        [frame(), Frame(**{**frame().arrays(), "lq_depth": np.full(CAMERA.shape, np.nan, np.float32)})])))
    with caplog.at_level("WARNING"):
        dataset = parameters("dataset")
        masks = mask_store(FrameStore(tmp_path / "aligned.zarr"), MaskParams.from_params(dataset["mask"]),
                           LqMaskParams.from_params(dataset["lq_mask"]), Parallel(1))
        write_frame_store(tmp_path / "masked.zarr", masks)
    masked = FrameStore(tmp_path / "masked.zarr")
    assert "blank" in masked.empty_frames and "blank" not in masked.usable_frame_ids
    assert "Frame blank: no valid lq_depth" in caplog.text


# --- 4. the calibration gate ------------------------------------------------------------------

def test_an_extrinsic_with_a_large_residual_is_refused(rig_params):
    calibration = {"T_lq_from_hq": np.eye(4).tolist(), "rmse_mm": 291.4, "num_frames": 10}
    with pytest.raises(InputError, match=r"RMSE is 291.4 mm, above dataset.calibration.max_rmse_mm = 5.0.*"
                                         r"intrinsics.*calibration_residuals.png"):
        rig_extrinsic(rig_params, calibration, 5.0)
    np.testing.assert_array_equal(rig_extrinsic(rig_params, {**calibration, "rmse_mm": 1.2}, 5.0), np.eye(4))


# --- 5. data loss -----------------------------------------------------------------------------

def test_the_simulator_never_replaces_frames_it_did_not_write(tmp_path):
    folder = tmp_path / "frames"
    folder.mkdir()
    np.savez(folder / "captured.npz", a=np.zeros(1))
    stream = NpzStream(["00000"], iter([{"a": np.ones(1)}]), writer="simulate")
    with pytest.raises(InputError, match="holds files that simulate did not write.*simulate.overwrite"):
        write_npz_folder(folder, stream)
    assert (folder / "captured.npz").is_file()
    write_npz_folder(folder, NpzStream(["00000"], iter([{"a": np.ones(1)}]), writer="simulate", overwrite=True))
    write_npz_folder(folder, NpzStream(["00001"], iter([{"a": np.ones(1)}]), writer="simulate"))  # its own: fine
    assert sorted(p.name for p in folder.glob("*.npz")) == ["00001.npz"]


def test_import_refuses_existing_ids_and_writes_nothing_when_one_file_is_bad(tmp_path):
    from depth_denoise.frames.importing import import_original

    rgb = np.zeros((*CAMERA.shape, 3), np.uint8)
    good = {"rs_rgb": rgb, "rs_depth": np.full(CAMERA.shape, 800, np.uint16), "zv_rgb": rgb,
            "zv_depth": np.full(CAMERA.shape, 800.0, np.float32)}
    sources = tmp_path / "original"
    sources.mkdir()
    np.savez(sources / "a.npz", **good)
    np.savez(sources / "b.npz", **{**good, "rs_depth": np.full(CAMERA.shape, 200, np.uint8)})
    with pytest.raises(InputError, match="b.npz: lq_depth is uint8"):
        import_original([sources], tmp_path / "frames")
    assert not (tmp_path / "frames").exists() or not any((tmp_path / "frames").iterdir())  # nothing written
    (sources / "b.npz").unlink()
    assert import_original([sources], tmp_path / "frames") == ["a"]
    assert import_original([sources], tmp_path / "frames") == []  # the same pair: already imported
    np.savez(sources / "a.npz", **{**good, "rs_depth": np.full(CAMERA.shape, 801, np.uint16)})
    with pytest.raises(InputError, match="already holds frame.*a with other contents.*--overwrite"):
        import_original([sources], tmp_path / "frames")
    assert import_original([sources], tmp_path / "frames", overwrite=True) == ["a"]


def test_zero_frames_is_refused(rig_params):
    with pytest.raises(InputError, match="simulate.num_frames must be an integer >= 1, got 0"):
        SimulatedRig.from_params({**parameters("simulate"), "num_frames": 0}, rig_params)


# --- 6. parameters ----------------------------------------------------------------------------

@pytest.mark.parametrize(("change", "message"), [
    ({"batch_size": 0}, "train.batch_size must be an integer >= 1, got 0"),
    ({"image_scale": 2.0}, "train.image_scale must be a number > 0 and <= 1, got 2.0"),
])
def test_bad_training_parameters_are_named(change, message):
    with pytest.raises(InputError, match=message):
        TrainParams.from_params({**parameters("train"), **change})


# --- 7. short errors --------------------------------------------------------------------------

def test_a_user_error_prints_as_one_line_with_the_node(project):
    result = kedro(project, "--pipeline=simulate", "--params", "simulate.num_frame=3")
    output = result.stdout + result.stderr
    assert result.returncode != 0 and "Traceback" not in output
    assert "node simulate_" in output and "simulate.num_frame is not known (did you mean num_frames?)" in output
    assert "Traceback" in (project / "logs" / "last_error.log").read_text()


# --- 8. the rest ------------------------------------------------------------------------------

def test_a_resolution_that_cannot_fit_in_memory_is_refused_up_front(rig_params):
    rig = SimulatedRig.from_params({**parameters("simulate"), "resolution_scale": 5.0}, rig_params)
    with pytest.raises(InputError, match=r"simulate.resolution_scale = 5.0 with 2 worker\(s\) needs about .* GB"):
        rig.check_memory(2)
    tiny = {**parameters("simulate"), "resolution_scale": TINY["resolution_scale"]}
    SimulatedRig.from_params(tiny, rig_params).check_memory(2)


def test_workers_end_when_their_parent_is_killed(tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(
        "import os, sys, time\n"
        "from depth_denoise.parallel import ordered_map\n"
        "def work(item):\n"
        "    os.write(1, f'{os.getpid()}\\n'.encode())  # one write: the two workers' lines never interleave\n"
        "    time.sleep(60)\n"
        "if __name__ == '__main__':\n"
        "    sys.path.insert(0, os.path.dirname(__file__))\n"
        "    list(ordered_map(work, range(2), 2))\n")
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True, cwd=tmp_path,
                              env={**os.environ, "PYTHONPATH": str(tmp_path)})
    try:
        workers = [int(parent.stdout.readline()) for _ in range(2)]
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(10)
        deadline = time.monotonic() + 20
        while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not any(_alive(pid) for pid in workers)
    finally:
        for pid in workers if "workers" in dir() else []:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_files_keep_the_umask_mode(tmp_path):
    previous = os.umask(0o022)
    try:
        with atomic_file(tmp_path / "x.bin") as file:
            file.write(b"x")
        save_raw_pair(tmp_path / "y.npz", RawPair(**{k: (v.astype(np.float32) if v.dtype != np.uint8 else v)
                                                     for k, v in raw(np.full(CAMERA.shape, 800.0)).items()}))
    finally:
        os.umask(previous)
    assert (tmp_path / "x.bin").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "y.npz").stat().st_mode & 0o777 == 0o644


def test_report_on_a_wrong_metrics_file_names_it(tmp_path):
    from depth_denoise.evaluation.report import report_text as report

    (tmp_path / "metrics.json").write_text("{not json")
    with pytest.raises(InputError, match=f"{tmp_path / 'metrics.json'}: not valid JSON"):
        report(tmp_path)
    (tmp_path / "metrics.json").write_text(json.dumps({"something": 1}))
    with pytest.raises(InputError, match="not the metrics of `kedro run --pipeline=evaluate`"):
        report(tmp_path)


class Unsafe:
    """Not a tensor, not a plain container: torch's weights-only loading refuses it."""


def test_a_checkpoint_torch_refuses_is_a_clear_error(tmp_path):
    torch.save({"state_dict": {}, "payload": Unsafe()}, tmp_path / "unsafe.ckpt")
    with pytest.raises(InputError, match="unsafe.ckpt: torch refuses to load it"):
        load_network(tmp_path / "unsafe.ckpt")
    with pytest.raises(InputError, match="absent.ckpt: no checkpoint here") as absent:
        load_network(tmp_path / "absent.ckpt")
    assert with_rerun(absent.value).endswith("no checkpoint here: rerun kedro run --pipeline=train")


def test_a_command_leaves_its_objects_out_of_the_last_garbage_collections_at_exit():
    """`depth-denoise`, as `kedro run` and a training process (`entry.exit_without_collecting`),
    exits without Python's final collections walking every object torch and Lightning made."""
    script = ("import atexit, gc\n"
              "atexit.register(lambda: print('frozen at exit:', gc.get_freeze_count()))\n"  # first: runs last
              "from depth_denoise.commands import main\n"
              "main(['--help'])\n")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert int(result.stdout.rsplit(":", 1)[1]) > 1000, result.stdout[-500:]


def test_an_entry_point_imports_with_the_collector_off_then_leaves_the_imports_out_of_it():
    """A training process's imports (`entry.importing_without_collecting`): no collection runs
    while they run, and the objects they made are frozen after them."""
    script = ("import gc\n"
              "from depth_denoise.entry import importing_without_collecting\n"
              "with importing_without_collecting():\n"
              "    off = not gc.isenabled()\n"
              "    import depth_denoise.geometry\n"
              "print(off, gc.isenabled(), gc.get_freeze_count())\n")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    off, on_after, frozen = result.stdout.split()
    assert off == "True" and on_after == "True" and int(frozen) > 50000, result.stdout  # 6.6 k before, 91 k after
