"""The `depth-denoise` command (tools around the pipelines; `kedro` runs the pipelines)."""

from __future__ import annotations

import argparse
import json
import logging
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from tqdm.auto import tqdm

from depth_denoise.config import load_parameters
from depth_denoise.errors import USER_ERRORS, InputError
from depth_denoise.evaluation import headline
from depth_denoise.frames import RawFrames, load_original_pair
from depth_denoise.frames.lq import DenoisedStream, LqFrames, save_denoised, write_denoised
from depth_denoise.geometry import Camera
from depth_denoise.hooks import with_rerun
from depth_denoise.locks import DataLock
from depth_denoise.masking import LqMaskParams
from depth_denoise.model.export import FORMATS, export
from depth_denoise.model.predict import Denoiser, denoise_lq_frame, denoise_lq_frames
from depth_denoise.rig.capture import CaptureError, capture_pairs
from depth_denoise.rig.realsense import RealSenseCamera
from depth_denoise.rig.zivid import ZividCamera

logger = logging.getLogger(__name__)


def import_original(sources: list[Path], out: Path, overwrite: bool = False) -> list[str]:
    """Convert the original project's .npz files (or folders of them) into raw pairs in `out`;
    returns the frame ids written (file stems). Colors are converted from BGR to RGB. Every file
    is checked before any is written; ids `out` already holds are refused unless `overwrite`."""
    for source in sources:
        if not source.exists():
            raise InputError(f"{source} does not exist")
    files = sorted(f for source in sources for f in (source.glob("*.npz") if source.is_dir() else [source]))
    if not files:
        raise InputError(f"no .npz files in {', '.join(map(str, sources))}")
    frames = RawFrames(out)
    taken = sorted({file.stem for file in files} & set(frames.frame_ids))
    if taken and not overwrite:
        raise InputError(f"{out} already holds frame(s) {', '.join(taken[:5])}: refusing to replace them "
                         "(--overwrite replaces them)")
    for file in tqdm(files, desc="check", unit="pair"):
        load_original_pair(file)
    for file in tqdm(files, desc="import", unit="pair"):
        frames.save(file.stem, load_original_pair(file))
    logger.info("Imported %d pairs into %s", len(files), out)
    return [file.stem for file in files]


def capture(count: int, out: Path, calibration: bool, zivid_settings: Path | None, serial: str | None) -> list[str]:
    """Capture `count` pairs with the RealSense (LQ) and the Zivid (HQ) into `out`, one per Enter."""
    if count < 1:
        raise InputError(f"--frames must be at least 1, got {count}")
    lq, hq = RealSenseCamera(serial=serial), ZividCamera(zivid_settings)
    try:
        lq.open()
        hq.open()
        return capture_pairs(lq, hq, out, count, calibration)
    finally:
        hq.close()
        lq.close()


def report(reporting: Path) -> str:
    """The headline of an evaluation: the median metrics table of `reporting/metrics.json` and
    the figures beside it."""
    path = reporting / "metrics.json"
    if not path.is_file():
        raise InputError(f"{path} does not exist: run `kedro run --pipeline=evaluate` first")
    try:
        metrics = json.loads(path.read_text())
        table = headline(metrics)
    except json.JSONDecodeError as error:
        raise InputError(f"{path}: not valid JSON ({error})") from None
    except (KeyError, TypeError, AttributeError) as error:
        raise InputError(f"{path}: not the metrics of `kedro run --pipeline=evaluate` (no {error})") from None
    figures = sorted(str(p.relative_to(reporting)) for p in reporting.rglob("*.png"))
    return f"{table}\n\nmetrics: {path}\nfigures in {reporting}/: {', '.join(figures)}"


RECORDINGS = (".db3", ".bag")


def _denoiser_and_camera(checkpoint: Path | None, models: Path) -> tuple[Denoiser, Camera | None]:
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


def predict(inputs: list[Path], out: Path, checkpoint: Path | None, mask: str, models: Path,
            params: dict[str, Any]) -> None:
    """Denoise LQ-only frames (files, folders of them, or RealSense recordings) into `out` as
    `<id>.npz` and `<id>.png`, one frame in memory at a time; `params` are the project's
    parameters (`config.load_parameters`)."""
    denoiser, rig_camera = _denoiser_and_camera(checkpoint, models)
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


def live(playback: Path | None, serial: str | None, checkpoint: Path | None, mask: str, models: Path,
         save: Path | None, frames: int | None, params: dict[str, Any]) -> float:
    """Denoise a connected D435's stream (or a recording's) frame by frame, printing the frame
    rate; with `save`, each frame's result goes there. Returns the mean frames per second."""
    denoiser, _ = _denoiser_and_camera(checkpoint, models)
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


def export_model(kind: str, out: Path | None, checkpoint: Path | None, models: Path, params: dict[str, Any]) -> Path:
    """`model/export.py`'s export of the trained model for the LQ camera's frames, by default to
    data/06_models/denoiser.onnx or denoiser.pt."""
    denoiser, camera = _denoiser_and_camera(checkpoint, models)
    target = out or models / FORMATS.get(kind, "denoiser")
    return export(denoiser.module, camera or _parameters_camera(params), denoiser.image_scale, target, kind)


def _parameters_camera(params: dict[str, Any]) -> Camera:
    return Camera.from_dict(params["rig"]["lq"], "rig.lq")


def main(argv: list[str] | None = None) -> int:
    """Entry point of `depth-denoise`."""
    parser = argparse.ArgumentParser(prog="depth-denoise", description=__doc__)
    parser.add_argument("--env", default=None,
                        help="the configuration environment, as kedro run --env (default: conf/local over conf/base)")
    commands = parser.add_subparsers(dest="command", required=True)
    importer = commands.add_parser("import", help="import the original project's captures (rs_*/zv_* keys, BGR)")
    importer.add_argument("sources", nargs="+", type=Path, help=".npz files or folders of them")
    importer.add_argument("--out", type=Path, default=Path("data/01_raw/frames"), help="raw frames folder")
    importer.add_argument("--overwrite", action="store_true", help="replace frames with the same ids")
    capturer = commands.add_parser("capture", help="capture pairs with a RealSense D435 (LQ) and a Zivid One+ (HQ)")
    capturer.add_argument("--frames", type=int, default=1, help="pairs to capture (each waits for Enter)")
    target = capturer.add_mutually_exclusive_group()
    target.add_argument("--out", type=Path, default=None, help="folder of the pairs (default data/01_raw/frames)")
    target.add_argument("--calibration", action="store_true", help="ChArUco captures into data/01_raw/calibration")
    capturer.add_argument("--zivid-settings", type=Path, default=None,
                          help="Zivid settings YAML (default: the SDK's capture assistant)")
    capturer.add_argument("--serial", default=None, help="the RealSense's serial number, when several are connected")
    predictor = commands.add_parser("predict", help="denoise LQ-only frames: .npz, PNG pairs, folders, recordings")
    predictor.add_argument("inputs", nargs="+", type=Path, help="files, folders or .db3/.bag recordings")
    predictor.add_argument("--out", type=Path, required=True, help="folder of the denoised <id>.npz and <id>.png")
    for sub in (predictor, live_parser := commands.add_parser("live", help="denoise a connected D435's stream")):
        sub.add_argument("--checkpoint", type=Path, default=None, help="default: data/06_models/model.json's")
        sub.add_argument("--mask", choices=("lq", "none"), default="lq", help="the network's mask (default lq)")
        sub.add_argument("--models", type=Path, default=Path("data/06_models"), help=argparse.SUPPRESS)
    live_parser.add_argument("--playback", type=Path, default=None, help="a recording instead of the device")
    live_parser.add_argument("--serial", default=None, help="the RealSense's serial number")
    live_parser.add_argument("--save", type=Path, default=None, help="a folder for every denoised frame")
    live_parser.add_argument("--frames", type=int, default=None, help="stop after this many frames")
    exporter = commands.add_parser("export", help="export the trained network (ONNX or TorchScript)")
    exporter.add_argument("--format", choices=tuple(FORMATS), default="onnx", dest="kind")
    exporter.add_argument("--out", type=Path, default=None, help="default data/06_models/denoiser.onnx or .pt")
    exporter.add_argument("--checkpoint", type=Path, default=None, help="default: data/06_models/model.json's")
    exporter.add_argument("--models", type=Path, default=Path("data/06_models"), help=argparse.SUPPRESS)
    reporter = commands.add_parser("report", help="print the evaluation's headline figures and where the plots are")
    reporter.add_argument("--reporting", type=Path, default=Path("data/08_reporting"), help="reporting folder")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")
    lock = DataLock(Path("data"))
    try:
        if args.command == "import":
            lock.acquire("depth-denoise import")
            import_original(args.sources, args.out, args.overwrite)
        elif args.command == "capture":
            lock.acquire("depth-denoise capture")
            out = args.out or Path("data/01_raw") / ("calibration" if args.calibration else "frames")
            capture(args.frames, out, args.calibration, args.zivid_settings, args.serial)
        elif args.command == "predict":
            predict(args.inputs, args.out, args.checkpoint, args.mask, args.models, load_parameters(env=args.env))
        elif args.command == "export":
            print(export_model(args.kind, args.out, args.checkpoint, args.models, load_parameters(env=args.env)))
        elif args.command == "live":
            live(args.playback, args.serial, args.checkpoint, args.mask, args.models, args.save, args.frames,
                 load_parameters(env=args.env))
        else:
            print(report(args.reporting))
    except KeyboardInterrupt:
        parser.exit(130, "depth-denoise: stopped; the pairs captured so far are kept\n")
    except (*USER_ERRORS, CaptureError) as error:
        parser.exit(2, f"depth-denoise: error: {with_rerun(error)}\n")
    finally:
        lock.release()
    return 0
