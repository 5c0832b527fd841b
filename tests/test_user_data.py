"""What the user owns is never destroyed: `depth-denoise predict` writes into its output folder
beside the user's files, never over its inputs, and reports a failed frame with the others done."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from depth_denoise.commands import main
from tests.helpers import SMALL_RIG, lq_png_pair, save_checkpoint, trained_project


@pytest.fixture
def small(project, monkeypatch):
    """A project with an (untrained) model, a 40x30 LQ camera in the environment `small`, as cwd."""
    trained_project(project)
    (project / "conf" / "small").mkdir()
    (project / "conf" / "small" / "parameters.yml").write_text(SMALL_RIG)
    monkeypatch.chdir(project)
    return project


def predict(*args: str) -> int:
    try:
        return main(["--env", "small", "predict", *args])
    except SystemExit as exit_:
        return exit_.code


def test_predict_writes_beside_the_users_files_and_replaces_only_its_own(small, tmp_path, capsys):
    inputs, out = tmp_path / "in", tmp_path / "out"
    lq_png_pair(inputs, "a", gray=90)
    lq_png_pair(inputs, "b", gray=90)
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "b.png").write_bytes(b"my picture")  # the name of one of predict's outputs
    assert predict(str(inputs), "--out", str(out)) == 1
    err = capsys.readouterr().err
    assert "1 of 2 frames denoised" in err and "b.png is not a file predict wrote" in err and "Traceback" not in err
    assert (out / "notes.txt").read_text() == "mine" and (out / "b.png").read_bytes() == b"my picture"
    assert np.load(out / "a.npz")["depth"].shape == (30, 40)
    first = (out / "a.npz").read_bytes()
    (out / "b.png").unlink()
    assert predict(str(inputs), "--out", str(out)) == 0  # a rerun replaces its own files only
    assert (out / "a.npz").read_bytes() == first and (out / "b.npz").is_file()
    assert (out / "notes.txt").read_text() == "mine"
    (out / "b.png").write_bytes(b"again mine")
    assert predict(str(inputs), "--out", str(out), "--overwrite") == 0
    assert cv2.imread(str(out / "b.png"), cv2.IMREAD_UNCHANGED).dtype == np.uint16


def test_predict_refuses_an_output_that_is_or_is_inside_an_input(small, tmp_path, capsys):
    inputs = tmp_path / "in"
    lq_png_pair(inputs, "a", gray=90)
    before = sorted((p.name, p.read_bytes()) for p in inputs.iterdir())
    for out in (inputs, inputs / "denoised"):
        assert predict(str(inputs), "--out", str(out)) == 2
        assert "give the denoised frames a folder of their own" in capsys.readouterr().err
    assert sorted((p.name, p.read_bytes()) for p in inputs.iterdir()) == before  # the input untouched
    assert predict(str(inputs / "a_color.png"), "--out", str(inputs / "a_color.png")) == 2


def test_a_failed_frame_is_reported_with_the_others_done(small, tmp_path, capsys):
    inputs, out = tmp_path / "in", tmp_path / "here"
    for frame_id in ("a", "c"):
        lq_png_pair(inputs, frame_id, gray=90)
    lq_png_pair(inputs, "b", (20, 10), gray=90)
    assert predict(str(inputs), "--out", str(out)) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "2 of 3 frames denoised" in err and "b: the frame is 20x10" in err
    assert sorted(p.name for p in out.glob("*.npz")) == ["a.npz", "c.npz"]
    assert predict(str(inputs / "a_color.png"), "--out", ".") == 0  # the current folder is a folder too
    assert (Path.cwd() / "a.npz").is_file() and (Path.cwd() / "conf").is_dir()


def original_pairs(folder: Path, count: int, shape: tuple[int, int] = (270, 480)) -> Path:
    """`count` files of the original project's format (rs_*/zv_* keys, BGR)."""
    folder.mkdir()
    rng = np.random.default_rng(0)
    for index in range(count):
        rgb = rng.integers(0, 255, (*shape, 3), dtype=np.uint8)
        np.savez(folder / f"{index:04d}.npz", rs_rgb=rgb, rs_depth=np.full(shape, 800 + index, np.uint16),
                 zv_rgb=rgb, zv_depth=rng.uniform(700, 900, shape).astype(np.float32))
    return folder


def test_the_simulator_refuses_a_folder_an_import_added_to(tmp_path):
    from depth_denoise.files import NpzStream, write_npz_folder
    from depth_denoise.frames.importing import import_original

    frames = tmp_path / "frames"
    write_npz_folder(frames, NpzStream(["00000"], iter([{"a": np.ones(1)}]), writer="simulate"))
    import_original([original_pairs(tmp_path / "orig", 1, (6, 8))], frames)
    with pytest.raises(ValueError, match="holds files that simulate did not write \\(import wrote some"):
        write_npz_folder(frames, NpzStream(["00000"], iter([{"a": np.ones(1)}]), writer="simulate"))
    assert sorted(p.name for p in frames.glob("*.npz")) == ["0000.npz", "00000.npz"]  # the import kept


def test_an_import_killed_midway_resumes_when_run_again(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    sources, out = original_pairs(tmp_path / "orig", 60), tmp_path / "data" / "01_raw" / "frames"
    command = [str(Path(sys.executable).with_name("depth-denoise")), "import", str(sources), "--out", str(out)]
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while len(list(out.glob("[0-9]*.npz"))) < 3 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    written = len(list(out.glob("[0-9]*.npz")))
    assert 3 <= written < 60
    result = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert sorted(p.stem for p in out.glob("*.npz")) == [f"{index:04d}" for index in range(60)]
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == [".written_by"]  # no temporary left


def _marked(marker: str) -> list[int]:
    """The pids of live processes whose environment holds `marker` (not zombies)."""
    found = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                if marker.encode() in (proc / "environ").read_bytes() and " Z " not in (proc / "stat").read_text():
                    found.append(int(proc.name))
            except OSError:
                pass
    return found


SCRIPT = """
import sys
import time

import depth_denoise.parallel as parallel

if __name__ == "__mp_main__":  # the pools' fork server imports this file: a start as slow as its
    time.sleep(1.5)            # imports of the stages (2-3 s here), without their CPU
parallel.STAGE_MODULES = ()    # (which it then does not import)

if __name__ == "__main__":
    print("pool", flush=True)
    list(parallel.ordered_map(time.sleep, [0.05] * 400, 2))
"""


@pytest.mark.slow(seconds=5)
def test_workers_end_with_their_parent_killed_at_any_moment_of_their_start(tmp_path):
    """SIGKILL of a process at a random moment of its pool's first 2.5 s (while the pool's fork
    server starts, then while its workers start and run), five processes at once (each on its own
    thread here): no worker (nor the fork server, nor multiprocessing's resource tracker) outlives it."""
    import os
    import random
    import signal
    import subprocess
    import sys
    import time
    from concurrent.futures import ThreadPoolExecutor

    script = tmp_path / "stage.py"
    script.write_text(SCRIPT)

    def outlived(attempt: int) -> int:
        """How many processes outlived the stage started and killed for `attempt`."""
        value = f"{tmp_path.name}_{attempt}"
        process = subprocess.Popen([sys.executable, str(script)], env={**os.environ, "DD_ORPHAN_TEST": value},
                                   stdout=subprocess.PIPE, text=True)
        marker = f"DD_ORPHAN_TEST={value}"
        assert process.stdout.readline() == "pool\n"
        time.sleep(random.Random(attempt).uniform(0.0, 2.5))
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        deadline = time.monotonic() + 20
        while _marked(marker) and time.monotonic() < deadline:
            time.sleep(0.2)
        left = _marked(marker)
        for pid in left:
            os.kill(pid, signal.SIGKILL)
        return len(left)

    with ThreadPoolExecutor(5) as attempts:
        assert list(attempts.map(outlived, range(5))) == [0] * 5, "processes outlived their parent"


def test_a_checkpoint_of_another_architecture_than_model_json_says_is_refused(tmp_path):
    import json

    from depth_denoise.deploy import Denoiser
    from depth_denoise.model.module import DenoiseModule

    save_checkpoint(DenoiseModule(channels=4), tmp_path / "best.ckpt")
    eight = dict(DenoiseModule(channels=8).hparams)
    summary = {"checkpoint": "best.ckpt", "image_scale": 0.25, "hyperparameters": eight}
    (tmp_path / "model.json").write_text(json.dumps(summary))
    with pytest.raises(ValueError, match=r"best.ckpt: channels is 4 but .*model.json says 8"):
        Denoiser.from_summary(summary, tmp_path)
    assert Denoiser.from_summary({**summary, "hyperparameters": {"channels": 4}}, tmp_path).network.channels == 4


def test_a_split_with_a_frame_in_two_lists_or_an_unknown_frame_is_refused(tmp_path):
    from depth_denoise.frames import FrameStore, FrameStream, write_frame_store
    from depth_denoise.frames.provenance import check_split_of
    from tests.scenes import CAMERA, render, sphere

    frame, _ = render([sphere(0.04, (0.0, 0.0, 0.04))])
    write_frame_store(tmp_path / "masked.zarr", FrameStream(["a", "b", "c"], CAMERA, np.eye(4), iter([frame] * 3)))
    masked = FrameStore(tmp_path / "masked.zarr")
    split = {"train": ["a"], "val": ["b"], "test": ["c"], "masked_store": masked.store_id}
    check_split_of(split, masked)
    with pytest.raises(ValueError, match="frame\\(s\\) c in both train and test") as both:
        check_split_of({**split, "train": ["a", "c"]}, masked)
    assert both.value.stage == "split"
    with pytest.raises(ValueError, match="frame\\(s\\) zz that .*masked.zarr does not hold"):
        check_split_of({**split, "test": ["c", "zz"]}, masked)


def test_a_store_with_a_missing_or_damaged_chunk_is_an_error_naming_the_frame(tmp_path):
    from dataclasses import replace

    from depth_denoise.frames import FrameStore, FrameStream, write_frame_store
    from tests.scenes import CAMERA, render, sphere

    frame, _ = render([sphere(0.04, (0.0, 0.0, 0.04))])
    frame = replace(frame, mask=np.zeros(CAMERA.shape, bool))  # an all-fill-value chunk is written too
    stream = FrameStream(["a", "b", "c"], CAMERA, np.eye(4), iter([frame] * 3), with_mask=True)
    write_frame_store(tmp_path / "masked.zarr", stream)
    store = FrameStore(tmp_path / "masked.zarr")
    assert not store[0].mask.any() and store[-1].lq_depth.shape == CAMERA.shape
    (tmp_path / "masked.zarr" / "mask" / "c" / "1" / "0" / "0").unlink()
    with pytest.raises(ValueError, match=r"masked.zarr: frame b \(mask/c/1/0/0\) is missing"):
        store[1]
    chunk = tmp_path / "masked.zarr" / "lq_depth" / "c" / "2" / "0" / "0"
    chunk.write_bytes(chunk.read_bytes()[:20])
    with pytest.raises(ValueError, match=r"masked.zarr: frame c \(lq_depth/c/2/0/0\) does not decode"):
        store.frame("c")


CASES = {  # what the one line says, for each broken copy of a tiny project (`_broken`)
    "eight_bit": "00000.npz: lq_depth is uint8",
    "negative": "00000.npz: lq_depth has negative depth",
    "metres": "00000.npz: lq_depth has median 0.8",
    "rgb_size": "00000.npz: lq_rgb is",
    "truncated": "00001.npz: not a readable .npz file",
    "locked": ".lock: Is a directory",
    "section": "parameter datset is not known (did you mean dataset?)",
    "rmse": "parameter dataset.calibration.max_rmse_mm must be a number, got 'abc'",
    "imported": "holds files that simulate did not write (import",
    "memory": "parameter simulate.resolution_scale = 8 with",
}


def _broken(tiny_project: Path, case: str) -> tuple[str, dict]:
    """Break the tiny project as `case` says; the pipeline and the parameters to run it with."""
    frames = tiny_project / "data" / "01_raw" / "frames"
    raw = dict(np.load(frames / "00000.npz"))
    depth = raw["lq_depth"]
    changed = {"eight_bit": {"lq_depth": np.full(depth.shape, 200, np.uint8)},
               "negative": {"lq_depth": np.full(depth.shape, -800.0, np.float32)},
               "metres": {"lq_depth": np.full(depth.shape, 0.8, np.float32)},
               "rgb_size": {"lq_rgb": raw["lq_rgb"][:-2]}}.get(case)
    if changed:
        np.savez(frames / "00000.npz", **{**raw, **changed})
    if case == "truncated":
        (frames / "00001.npz").write_bytes((frames / "00001.npz").read_bytes()[:100])
    if case == "locked":
        (tiny_project / "data" / ".lock").mkdir()  # a lock file that cannot be opened: an OSError naming it
    if case == "imported":
        with (frames / ".written_by").open("a") as marker:
            marker.write("import\n")  # as `depth-denoise import` marks the pairs it adds
    pipeline = {"imported": "simulate", "memory": "simulate"}.get(case, "dataset")
    params = {"section": {"datset": {"workers": 1}}, "rmse": {"dataset": {"calibration": {"max_rmse_mm": "abc"}}},
              "memory": {"simulate": {"resolution_scale": 8}}}.get(case, {"dataset": {"workers": 1}})
    return pipeline, params


#: the node each case fails in (run alone: the error is the same, the run shorter)
NODES = {"imported": "simulate_frames", "memory": "simulate_frames", "rmse": "calibrate", "section": "calibrate"}


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_user_error_is_one_message_naming_the_file_or_parameter(tiny_project, case):
    """Errors raised inside a dataset's load (which Kedro wraps), OS errors, parameters of the
    wrong type, an unknown section, a resolution that cannot fit: `user_error` finds the one
    line (what `kedro run` prints, as the next test shows through the command itself and its
    worker processes; here one worker, so no pool's start is paid per case)."""
    from tests.helpers import one_line_user_error, run

    pipeline, params = _broken(tiny_project, case)
    with pytest.raises(Exception) as raised:
        run(tiny_project, pipeline, params, nodes=[NODES.get(case, "align")])
    assert CASES[case] in one_line_user_error(raised), repr(raised.value)


@pytest.mark.slow(seconds=10)
def test_kedro_run_prints_a_user_error_raised_in_a_dataset_as_one_line(tiny_project):
    import os
    import subprocess
    import sys

    _broken(tiny_project, "eight_bit")
    kedro = Path(sys.executable).with_name("kedro")
    result = subprocess.run([str(kedro), "run", "--pipeline=dataset", "--nodes=align"], cwd=tiny_project,
                            capture_output=True,
                            text=True, timeout=300, env={**os.environ, "KEDRO_DISABLE_TELEMETRY": "true",
                                                          "COLUMNS": "400"})
    output = result.stdout + result.stderr
    errors = [line for line in output.splitlines() if line.startswith("Error: ")]
    assert result.returncode != 0 and "Traceback" not in output, output[-3000:]
    assert len(errors) == 1 and CASES["eight_bit"] in errors[0], output[-3000:]


def test_a_full_disk_is_one_line_naming_what_was_written(tiny_project):
    """In this process, as test_every_user_error_is_one_message_naming_the_file_or_parameter: the
    one line `kedro run` prints is the one `user_error` finds (a 64 KiB tmpfs over 02_aligned)."""
    import subprocess

    from tests.helpers import one_line_user_error, run

    aligned = tiny_project / "data" / "02_aligned"
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(aligned)], capture_output=True)
    if mounted.returncode != 0:
        pytest.skip(f"a small tmpfs cannot be mounted here to fill ({mounted.stderr.decode().strip()})")
    try:
        with pytest.raises(Exception) as raised:
            run(tiny_project, "dataset", {"dataset": {"workers": 1}}, to_outputs=["aligned_frames"])
    finally:
        subprocess.run(["umount", str(aligned)], check=True)
    message = one_line_user_error(raised)
    assert "No space left on device" in message and "02_aligned" in message
