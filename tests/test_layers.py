"""The layering rule of DESIGN.md: the library packages never import Kedro."""

import subprocess
import sys

LIBRARY = ("geometry", "rig", "calibration", "masking", "augmentation", "model", "evaluation", "frames", "params",
           "figures", "parallel", "files")


def test_the_library_packages_import_without_kedro():
    code = "\n".join([
        "import importlib, sys",
        f"for package in {LIBRARY!r}:",
        "    importlib.import_module(f'depth_denoise.{package}')",
        "    loaded = [m for m in sys.modules if m == 'kedro' or m.startswith('kedro.')]",
        "    if loaded:",
        "        sys.exit(f'depth_denoise.{package} imported {loaded[0]}')",
    ])
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
