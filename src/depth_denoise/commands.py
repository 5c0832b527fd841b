"""The `depth-denoise` command (tools around the pipelines; `kedro` runs the pipelines)."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from tqdm.auto import tqdm

from depth_denoise.errors import USER_ERRORS, InputError
from depth_denoise.evaluation import headline
from depth_denoise.frames import RawFrames, load_original_pair
from depth_denoise.locks import DataLock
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


def main(argv: list[str] | None = None) -> int:
    """Entry point of `depth-denoise`."""
    parser = argparse.ArgumentParser(prog="depth-denoise", description=__doc__)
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
        else:
            print(report(args.reporting))
    except KeyboardInterrupt:
        parser.exit(130, "depth-denoise: stopped; the pairs captured so far are kept\n")
    except (*USER_ERRORS, CaptureError) as error:
        parser.exit(2, f"depth-denoise: error: {error}\n")
    finally:
        lock.release()
    return 0
