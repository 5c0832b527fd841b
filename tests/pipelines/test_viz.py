"""kedro-viz shows every pipeline, its datasets on layers, and the stages in order."""

import json

import pytest
from kedro.framework.cli.cli import KedroCLI

STAGES = ["simulate_frames", "calibrate", "align", "mask", "split", "augment", "train", "run_methods", "measure",
          "report"]


def test_the_exported_graph_has_every_pipeline_layers_and_stages_in_order(project, monkeypatch, capsys):
    """`kedro viz build` in the project's folder, through Kedro's command line in this process:
    kedro-viz builds in a process it forks, which has the pipelines' modules imported already (a
    new interpreter takes about 8 s to import them)."""
    monkeypatch.chdir(project)
    with pytest.raises(SystemExit) as exited:
        KedroCLI(project_path=project).main(["viz", "build"])
    assert exited.value.code == 0, capsys.readouterr()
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
