"""The deployed chain run on files, folders, RealSense recordings and a live D435, and the
trained network exported; what the `depth-denoise` command calls."""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from depth_denoise.deploy.chain import denoise_lq_frame, denoise_lq_frames
from depth_denoise.deploy.denoiser import Denoiser
from depth_denoise.deploy.export import FORMATS, export
from depth_denoise.errors import InputError
from depth_denoise.frames.lq import DenoisedStream, LqFrames, save_denoised, write_denoised
from depth_denoise.geometry import Camera
from depth_denoise.masking import LqMaskParams
from depth_denoise.rig.realsense import RealSenseCamera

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
        summary = {**summary, "checkpoint": Path(checkpoint).resolve().name}
        models = Path(checkpoint).resolve().parent
    rig = Path("data/01_raw/rig.yml")
    camera = Camera.from_dict(yaml.safe_load(rig.read_text())["lq"], f"{rig} lq") if rig.is_file() else None
    return Denoiser.from_summary(summary, models), camera


def denoise_paths(inputs: list[Path], out: Path, checkpoint: Path | None, mask: str, models: Path,
            params: dict[str, Any]) -> None:
    """Denoise LQ-only frames (files, folders of them, or RealSense recordings) into `out` as
    `<id>.npz` and `<id>.png`, one frame in memory at a time; `params` are the project's
    parameters (`config.load_parameters`)."""
    denoiser, rig_camera = trained_denoiser(checkpoint, models)
    lq_params = LqMaskParams.from_params(params["dataset"]["lq_mask"])
    for source in inputs:
        if not source.exists():
            raise InputError(f"{source} does not exist")

    def frames() -> Iterator[tuple[str, np.ndarray, np.ndarray]]:
        for source in inputs:
            if source.suffix in RECORDINGS:
                camera = RealSenseCamera(playback=source)
                camera.open()
                try:
                    for index, (rgb, depth) in enumerate(camera.stream()):
                        yield f"{source.stem}_{index:05d}", *denoise_lq_frame(rgb, depth, camera.camera, denoiser,
                                                                              lq_params, mask)
                finally:
                    camera.close()
                continue
            folder = LqFrames(source if source.is_dir() else source.parent)
            ids = folder.frame_ids if source.is_dir() else [_frame_id(source)]
            yield from denoise_lq_frames(folder, rig_camera or _parameters_camera(params), denoiser, lq_params, mask,
                                         ids).frames

    write_denoised(out, DenoisedStream(frames()))
    logger.info("Denoised frames written to %s", out)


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
    """`model/export.py`'s export of the trained model for the LQ camera's frames, by default to
    data/06_models/denoiser.onnx or denoiser.pt."""
    denoiser, camera = trained_denoiser(checkpoint, models)
    target = out or models / FORMATS.get(kind, "denoiser")
    return export(denoiser.module, camera or _parameters_camera(params), denoiser.image_scale, target, kind)


def _parameters_camera(params: dict[str, Any]) -> Camera:
    return Camera.from_dict(params["rig"]["lq"], "rig.lq")
