"""The default pipeline as `make demo` runs it, as a record: `kedro run` on the default simulated
data (it remakes data/, as `make demo` does), timed, with the metrics.json its evaluation wrote.
`bench/report.py` renders docs/results.md and the README's results table from this record.
Usage: python bench/demo.py
"""

from __future__ import annotations

import json
import subprocess
import time

from common import KEDRO, ROOT, Record


def main() -> None:
    start = time.perf_counter()
    subprocess.run([str(KEDRO), "run"], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    seconds = time.perf_counter() - start
    metrics = json.loads((ROOT / "data" / "08_reporting" / "metrics.json").read_text())
    record = Record("demo")
    record.add("kedro run (the default pipeline: simulate, dataset, train, evaluate)", seconds, "s")
    record.add("the deployed chain's IT/OT on the test split", metrics["deployed"]["it_ot_percent"], "%")
    record.add("the deployed chain's IT/OT on the unseen objects", metrics["unseen"]["deployed"]["it_ot_percent"], "%")
    record.save(metrics=metrics)


if __name__ == "__main__":
    main()
