"""kedro-viz shows every pipeline, its datasets on layers, and the stages in order."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

STAGES = ["simulate_frames", "calibrate", "align", "mask", "split", "augment", "train", "run_methods", "measure",
          "report"]


@pytest.mark.slow(seconds=15)
def test_the_exported_graph_has_every_pipeline_layers_and_stages_in_order(project):
    kedro = Path(sys.executable).with_name("kedro")
    result = subprocess.run([str(kedro), "viz", "build"], cwd=project, capture_output=True, text=True, timeout=300,
                            env={**os.environ, "KEDRO_DISABLE_TELEMETRY": "true"})
    assert result.returncode == 0, result.stdout + result.stderr
    graph = json.loads((project / "build" / "api" / "main").read_text())
    assert {p["id"] for p in graph["pipelines"]} == {"simulate", "dataset", "train", "evaluate", "hpo", "predict",
                                                  "__default__"}
    assert graph["layers"][0] == "raw" and graph["layers"][-1] == "reporting"
    datasets = [n for n in graph["nodes"] if n["type"] == "data"]
    assert datasets and all(n["layer"] for n in datasets), [n["name"] for n in datasets if not n["layer"]]
    names = {n["id"]: n["name"] for n in graph["nodes"]}
    default = {n["id"] for n in graph["nodes"] if "__default__" in n["pipelines"]}
    predecessors: dict[str, set[str]] = {}
    for edge in graph["edges"]:
        if edge["source"] in default and edge["target"] in default:
            predecessors.setdefault(names[edge["target"]], set()).add(names[edge["source"]])
    for earlier, later in zip(STAGES, STAGES[1:], strict=False):  # each stage feeds the next through the datasets
        assert earlier in ancestors(later, predecessors), (earlier, later)
    assert "train" not in ancestors("simulate_frames", predecessors)


def ancestors(name: str, predecessors: dict[str, set[str]]) -> set[str]:
    found, todo = set(), [name]
    while todo:
        for parent in predecessors.get(todo.pop(), ()):
            if parent not in found:
                found.add(parent)
                todo.append(parent)
    return found
