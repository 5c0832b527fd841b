"""The headline of an evaluation as text, read back from its metrics.json."""

from __future__ import annotations

import json
from pathlib import Path

from depth_denoise.errors import InputError
from depth_denoise.evaluation.score import headline

#: the sections of metrics.json a report names when an older version did not write them
SECTIONS = ("ablations", "regions")


def report_text(reporting: Path) -> str:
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
    missing = [key for key in SECTIONS if key not in metrics]
    note = (f"\n{path} has no {', '.join(missing)} (written by an older version: rerun "
            "`kedro run --pipeline=evaluate`)") if missing else ""
    return f"{table}\n\nmetrics: {path}\nfigures in {reporting}/: {', '.join(figures)}{note}"
