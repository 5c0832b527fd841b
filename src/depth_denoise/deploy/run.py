"""The deployed chain run on files, folders, RealSense recordings and a live D435, and the
trained network exported; what the `depth-denoise` command calls."""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from depth_denoise.deploy.chain import denoise_lq_file, denoise_lq_frame
from depth_denoise.deploy.denoiser import Denoiser
from depth_denoise.deploy.export import export
from depth_denoise.errors import CaptureError, FramesFailed, InputError
from depth_denoise.frames.lq import NO_LQ_FRAMES, DenoisedFolder, LqFrames, save_denoised
from depth_denoise.geometry import Camera
from depth_denoise.masking import LqMaskParams
from depth_denoise.rig.realsense import RealSenseCamera
from depth_denoise.tracking import TrackingParams, attach

logger = logging.getLogger(__name__)

RECORDINGS = (".db3", ".bag")


def trained_denoiser(checkpoint: Path | None, models: Path) -> tuple[Denoiser, Camera | None]:
    """The denoiser of `checkpoint` (at model.json's image scale) or of data/06_models/model.json,
    and the LQ camera of data/01_raw/rig.yml when there is one."""
    summary_path = models / "model.json"
    if not summary_path.is_file():
        raise InputError(f"{summary_path} does not exist: `kedro run --pipeline=train` makes it")
    summary = json.loads(summary_path.read_text())
    if checkpoint is not None:
        # the user's choice: model.json's hyperparameters are not this checkpoint's to check against
        summary = {**summary, "checkpoint": Path(checkpoint).resolve().name, "hyperparameters": {}}
        models = Path(checkpoint).resolve().parent
    rig = Path("data/01_raw/rig.yml")
    camera = Camera.from_dict(yaml.safe_load(rig.read_text())["lq"], f"{rig} lq") if rig.is_file() else None
    return Denoiser.from_summary(summary, models), camera


def denoise_paths(inputs: list[Path], out: Path, checkpoint: Path | None, mask: str, models: Path,
                  params: dict[str, Any], overwrite: bool = False) -> int:
    """Denoise LQ-only frames (files, folders of them, or RealSense recordings) into the folder
    `out` as `<id>.npz` and `<id>.png`, one frame in memory at a time, beside what `out` already
    holds (`DenoisedFolder`); `params` are the project's parameters (`config.load_parameters`).
    A frame that fails is reported with the others at the end (`FramesFailed`); returns the
    number of frames written."""
    denoiser, rig_camera = trained_denoiser(checkpoint, models)
    lq_params = LqMaskParams.from_params(params["dataset"]["lq_mask"])
    for source in inputs:
        if not source.exists():
            raise InputError(f"{source} does not exist")
        _check_apart(out, source)
    folder, written, failed = DenoisedFolder(out, overwrite), 0, []
    for frame_id, denoise in _frames(inputs, rig_camera or _parameters_camera(params), denoiser, lq_params, mask,
                                     failed):
        try:
            folder.save(frame_id, *denoise())
            written += 1
        except InputError as error:
            failed.append(str(error))
    if failed:
        raise FramesFailed(f"{written} of {written + len(failed)} frames denoised into {out}; {len(failed)} failed: "
                           + "; ".join(failed))
    if not written:
        raise InputError(f"{', '.join(map(str, inputs))}: no frame to denoise")
    logger.info("%d denoised frames written to %s", written, out)
    return written


def _check_apart(out: Path, source: Path) -> None:
    """Refuse an output folder that is the input `source` or lies inside it."""
    target, given = out.resolve(), source.resolve()
    if target == given or (source.is_dir() and given in target.parents):
        raise InputError(f"--out {out} is {'the input' if target == given else 'inside the input'} {source}: give "
                         "the denoised frames a folder of their own")


def _frames(inputs: list[Path], camera: Camera, denoiser: Denoiser, lq_params: LqMaskParams, mask: str,
            failed: list[str]) -> Iterator[tuple[str, Callable[[], tuple[np.ndarray, np.ndarray]]]]:
    """(frame id, the call that denoises it) for every frame of `inputs`, in order (files of the
    LQ `camera`; recordings carry their own); a recording that cannot be read, or a folder
    without frames, is added to `failed` and skipped."""
    for source in inputs:
        if source.suffix in RECORDINGS:
            recording = RealSenseCamera(playback=source)
            try:
                recording.open()
                for index, (rgb, depth) in enumerate(recording.stream()):
                    yield f"{source.stem}_{index:05d}", partial(denoise_lq_frame, rgb, depth, recording.camera,
                                                                 denoiser, lq_params, mask)
            except CaptureError as error:
                failed.append(f"{source}: {error}")
            finally:
                recording.close()
            continue
        folder = LqFrames(source if source.is_dir() else source.parent)
        ids = folder.frame_ids if source.is_dir() else [_frame_id(source)]
        if not ids:
            failed.append(f"{source}: {NO_LQ_FRAMES}")
        for frame_id in ids:
            yield frame_id, partial(denoise_lq_file, folder, frame_id, camera, denoiser, lq_params, mask)


def _frame_id(path: Path) -> str:
    """The frame id of an LQ file: `<id>.npz`, `<id>_color.png` or `<id>_depth.png`."""
    name = path.name.removesuffix(path.suffix)
    return name.removesuffix("_color").removesuffix("_depth")


def denoise_live(playback: Path | None, serial: str | None, checkpoint: Path | None, mask: str, models: Path,
                 save: Path | None, frames: int | None, params: dict[str, Any]) -> float:
    """Denoise a connected D435's stream (or a recording's) frame by frame, printing the frame
    rate; with `save`, each frame's result goes there. Returns the mean frames per second."""
    denoiser, _ = trained_denoiser(checkpoint, models)
    lq_params = LqMaskParams.from_params(params["dataset"]["lq_mask"])
    camera = RealSenseCamera(serial=serial, playback=playback)
    camera.open()
    count, start = 0, time.perf_counter()
    try:
        for rgb, depth in camera.stream():
            depth_out, region = denoise_lq_frame(rgb, depth, camera.camera, denoiser, lq_params, mask)
            if save is not None:
                save_denoised(save, f"{count:05d}", depth_out, region)
            count += 1
            rate = count / (time.perf_counter() - start)
            print(f"\rframe {count}: {rate:.1f} frames/s", end="", flush=True)
            if frames is not None and count >= frames:
                break
    finally:
        camera.close()
        print()
    return count / max(time.perf_counter() - start, 1e-9)


def export_trained(kind: str, out: Path | None, checkpoint: Path | None, models: Path, params: dict[str, Any]) -> Path:
    """`deploy/export.py`'s export of the trained model for the LQ camera's frames, by default into
    the models folder (data/06_models/denoiser.onnx or denoiser.pt), also stored with the MLflow
    run that trained model.json's checkpoint where that run was tracked."""
    denoiser, camera = trained_denoiser(checkpoint, models)
    exported = export(denoiser.network, camera or _parameters_camera(params), denoiser.image_scale, out or models, kind)
    run_id = json.loads((models / "model.json").read_text()).get("tracking_run") if checkpoint is None else None
    if run_id:  # model.json's checkpoint was trained in a tracked run: the export joins its artifacts
        attach(TrackingParams.from_project(params), Path("."), run_id, exported, "06_models")
    return exported


def _parameters_camera(params: dict[str, Any]) -> Camera:
    return Camera.from_dict(params["rig"]["lq"], "rig.lq")
