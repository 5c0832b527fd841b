"""The `depth-denoise` command: the tools around the pipelines (import, capture, predict, live,
export, report, runs), each a thin call into the library; `kedro run` runs the pipelines (`cli.py`)."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import click

from depth_denoise.config import load_parameters
from depth_denoise.entry import exit_without_collecting
from depth_denoise.errors import FramesFailed, user_error
from depth_denoise.hooks import with_rerun

DATA = Path("data")
MODELS = click.option("--models", type=Path, default=DATA / "06_models", hidden=True)
CHECKPOINT = click.option("--checkpoint", type=Path, default=None, help="default: data/06_models/model.json's")
MASK = click.option("--mask", type=click.Choice(("lq", "none")), default="lq",
                    help="the network's mask (default lq)")


@click.group(name="depth-denoise", help="Tools around the pipelines (`kedro run` runs the pipelines).")
@click.option("--env", default=None, help="the configuration environment, as kedro run --env (default: conf/local "
              "over conf/base)")
@click.pass_context
def depth_denoise(context: click.Context, env: str | None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")
    context.obj = env


def _parameters() -> dict[str, Any]:
    return load_parameters(env=click.get_current_context().obj)


def _locked(command: str) -> None:
    """Hold data/.lock for the rest of the command, as a `kedro run` does."""
    from depth_denoise.locks import DataLock

    lock = DataLock(DATA)
    lock.acquire(command)
    click.get_current_context().call_on_close(lock.release)


@depth_denoise.command("import", help="import the original project's captures (rs_*/zv_* keys, BGR)")
@click.argument("sources", nargs=-1, required=True, type=Path)
@click.option("--out", type=Path, default=DATA / "01_raw" / "frames", help="raw frames folder")
@click.option("--overwrite", is_flag=True, help="replace frames with the same ids")
def import_(sources: tuple[Path, ...], out: Path, overwrite: bool) -> None:
    from depth_denoise.frames.importing import import_original

    _locked("depth-denoise import")
    import_original(list(sources), out, overwrite)


@depth_denoise.command(help="capture pairs with a RealSense D435 (LQ) and a Zivid One+ (HQ)")
@click.option("--frames", type=int, default=1, help="pairs to capture (each waits for Enter)")
@click.option("--out", type=Path, default=None, help="folder of the pairs (default data/01_raw/frames)")
@click.option("--calibration", is_flag=True, help="ChArUco captures into data/01_raw/calibration")
@click.option("--zivid-settings", type=Path, default=None, help="Zivid settings YAML (default: the SDK's assistant)")
@click.option("--serial", default=None, help="the RealSense's serial number, when several are connected")
def capture(frames: int, out: Path | None, calibration: bool, zivid_settings: Path | None, serial: str | None) -> None:
    from depth_denoise.rig.capture import capture_session

    if out is not None and calibration:
        raise click.UsageError("--out and --calibration exclude each other")
    _locked("depth-denoise capture")
    capture_session(frames, out or DATA / "01_raw" / ("calibration" if calibration else "frames"), calibration,
                    zivid_settings, serial)


@depth_denoise.command(help="denoise LQ-only frames: .npz, PNG pairs, folders, recordings")
@click.argument("inputs", nargs=-1, required=True, type=Path)
@click.option("--out", type=Path, required=True, help="folder of the denoised <id>.npz and <id>.png (its other "
              "files stay)")
@click.option("--overwrite", is_flag=True, help="replace files in --out that predict did not write")
@CHECKPOINT
@MASK
@MODELS
def predict(inputs: tuple[Path, ...], out: Path, overwrite: bool, checkpoint: Path | None, mask: str,
            models: Path) -> None:
    from depth_denoise.deploy.run import denoise_paths

    denoise_paths(list(inputs), out, checkpoint, mask, models, _parameters(), overwrite)


@depth_denoise.command(help="denoise a connected D435's stream")
@CHECKPOINT
@MASK
@MODELS
@click.option("--playback", type=Path, default=None, help="a recording instead of the device")
@click.option("--serial", default=None, help="the RealSense's serial number")
@click.option("--save", type=Path, default=None, help="a folder for every denoised frame")
@click.option("--frames", type=int, default=None, help="stop after this many frames")
def live(checkpoint: Path | None, mask: str, models: Path, playback: Path | None, serial: str | None,
         save: Path | None, frames: int | None) -> None:
    from depth_denoise.deploy.run import denoise_live

    denoise_live(playback, serial, checkpoint, mask, models, save, frames, _parameters())


@depth_denoise.command(help="export the trained network (ONNX or TorchScript)")
@click.option("--format", "kind", type=click.Choice(("onnx", "torchscript")), default="onnx")
@click.option("--out", type=Path, default=None, help="default data/06_models/denoiser.onnx or .pt")
@CHECKPOINT
@MODELS
def export(kind: str, out: Path | None, checkpoint: Path | None, models: Path) -> None:
    from depth_denoise.deploy.run import export_trained

    click.echo(export_trained(kind, out, checkpoint, models, _parameters()))


@depth_denoise.command(help="print the evaluation's headline figures and where the plots are")
@click.option("--reporting", type=Path, default=DATA / "08_reporting", help="reporting folder")
def report(reporting: Path) -> None:
    from depth_denoise.evaluation.report import report_text

    click.echo(report_text(reporting))


@depth_denoise.command(help="list the tracked runs (MLflow) with their headline figures")
@click.option("--limit", type=int, default=20, help="the newest runs shown (default 20)")
def runs(limit: int) -> None:
    from depth_denoise.tracking import TrackingParams, runs_table

    click.echo(runs_table(TrackingParams.from_project(_parameters()), Path("."), limit))


def main(argv: list[str] | None = None) -> int:
    """Entry point of `depth-denoise`: 0, or exit code 2 with one line for a user-facing error, 1
    when some frames of a batch failed and the others were written (130 for Ctrl-C: what was
    captured so far is kept)."""
    exit_without_collecting()
    try:
        depth_denoise.main(args=argv, prog_name="depth-denoise", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("depth-denoise: stopped; the pairs captured so far are kept", err=True)
        raise SystemExit(130) from None
    except click.ClickException as error:
        error.show()
        raise SystemExit(error.exit_code) from None
    except Exception as raised:
        error = user_error(raised)
        if error is None:
            raise
        click.echo(f"depth-denoise: error: {with_rerun(error)}", err=True)
        raise SystemExit(1 if isinstance(error, FramesFailed) else 2) from None
    return 0
