"""The three `train.input_mask` modes side by side, on the data `make demo` left in data/.

Each mode is trained (`kedro run --pipeline=train --params train.input_mask=<mode>`) and
evaluated (`kedro run --pipeline=evaluate`) on the same split; the median L1 against the aligned
HQ depth (mm, 95 % interval) and IT/OT of the paper's chain (the HQ-derived mask) and of the
deployed chain (the LQ-only mask) are printed for the test split and the unseen objects. The
trained model and the reports `make demo` left are put back at the end.
Usage: python bench/input_mask.py
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KEDRO = Path(sys.executable).parent / "kedro"
MODES = ("hq", "lq", "none")
KEPT = ("data/06_models", "data/07_model_output", "data/08_reporting")  # what the runs overwrite


def kedro(*args: str) -> None:
    subprocess.run([str(KEDRO), "run", *args], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


def cell(section: dict) -> str:
    l1 = section["prediction_target"]["l1"]
    low, high = l1["ci95"]
    return f"{l1['median']:.2f} [{low:.2f}, {high:.2f}], IT/OT {section['it_ot_percent']:.1f} %"


def main() -> None:
    with tempfile.TemporaryDirectory() as saved:
        for folder in KEPT:
            shutil.copytree(ROOT / folder, Path(saved) / folder)
        try:
            rows = []
            for mode in MODES:
                kedro("--pipeline=train", f"--params=train.input_mask={mode}")
                kedro("--pipeline=evaluate")
                metrics = json.loads((ROOT / "data/08_reporting/metrics.json").read_text())
                rows.append((mode, [cell(section) for section in (metrics, metrics["deployed"], metrics["unseen"],
                                                                  metrics["unseen"]["deployed"])]))
        finally:
            for folder in KEPT:
                shutil.rmtree(ROOT / folder)
                shutil.copytree(Path(saved) / folder, ROOT / folder)
    print("train.input_mask: test paper chain (HQ mask) | test deployed | unseen paper chain | unseen deployed")
    for mode, cells in rows:
        print(f"  {mode:<5}", " | ".join(cells))


if __name__ == "__main__":
    main()
