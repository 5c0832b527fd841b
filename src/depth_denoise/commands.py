"""The `depth-denoise` command (tools around the pipelines; `kedro` runs the pipelines)."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from tqdm.auto import tqdm

from depth_denoise.frames import RawFrames, load_original_pair

logger = logging.getLogger(__name__)


def import_original(sources: list[Path], out: Path) -> list[str]:
    """Convert the original project's .npz files (or folders of them) into raw pairs in `out`;
    returns the frame ids written (file stems). Colors are converted from BGR to RGB."""
    for source in sources:
        if not source.exists():
            raise ValueError(f"{source} does not exist")
    files = sorted(f for source in sources for f in (source.glob("*.npz") if source.is_dir() else [source]))
    if not files:
        raise ValueError(f"no .npz files in {', '.join(map(str, sources))}")
    frames = RawFrames(out)
    for file in tqdm(files, desc="import", unit="pair"):
        frames.save(file.stem, load_original_pair(file))
    logger.info("Imported %d pairs into %s", len(files), out)
    return [file.stem for file in files]


def main(argv: list[str] | None = None) -> int:
    """Entry point of `depth-denoise`."""
    parser = argparse.ArgumentParser(prog="depth-denoise", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    importer = commands.add_parser("import", help="import the original project's captures (rs_*/zv_* keys, BGR)")
    importer.add_argument("sources", nargs="+", type=Path, help=".npz files or folders of them")
    importer.add_argument("--out", type=Path, default=Path("data/01_raw/frames"), help="raw frames folder")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")
    try:
        import_original(args.sources, args.out)
    except ValueError as error:
        parser.exit(2, f"depth-denoise: error: {error}\n")
    return 0
