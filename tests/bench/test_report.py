"""The benches' records and the docs table rendered from them."""

import json
import sys

import pytest

from tests.helpers import PROJECT

sys.path.insert(0, str(PROJECT / "bench"))
import common  # noqa: E402
import report  # noqa: E402


@pytest.fixture
def results(tmp_path, monkeypatch):
    monkeypatch.setattr(common, "RESULTS", tmp_path / "results")
    monkeypatch.setattr(report, "RESULTS", tmp_path / "results")
    monkeypatch.setattr(report, "DOC", tmp_path / "benchmarks.md")
    return tmp_path / "results"


def _bench(name, figures):
    record = common.Record(name)
    for figure, value, unit in figures:
        record.add(figure, value, unit)
    return record.save()


def test_a_record_names_its_commit_machine_and_command_and_the_report_renders_it(results, capsys):
    path = _bench("align", [("alignment of one pair", 69.4321, "ms"), ("share", 37.1, "%")])
    saved = json.loads(path.read_text())
    assert saved["bench"] == "align" and saved["machine"]["cores"] >= 1 and saved["machine"]["cpu"]
    assert len(saved["commit"].rstrip("+")) == 40 and saved["command"].startswith("python")
    assert saved["figures"][0] == {"figure": "alignment of one pair", "value": 69.4321, "unit": "ms"}
    assert "alignment of one pair: 69.43 ms" in capsys.readouterr().out  # printed as it is measured
    text = report.render()
    assert "| alignment of one pair | 69.43 ms |" in text and "| share | 37.1 % |" in text
    missing = next(line for line in text.splitlines() if line.startswith("No record yet: "))
    assert f"at commit `{saved['commit'][:12]}`" in text and "`simulate`" in missing and "`align`" not in missing


def test_rerunning_one_bench_leaves_the_others_tables_unchanged(results, monkeypatch):
    _bench("align", [("alignment of one pair", 69.4, "ms")])
    _bench("masking", [("IoU", 0.961, "")])
    report.main()
    before = report.DOC.read_text()
    _bench("masking", [("IoU", 0.97, "")])
    assert report.render() != before
    align = before.split("## `bench/masking.py`")[0]
    assert report.render().startswith(align)  # the align table, first in make bench's order, is the same text
    monkeypatch.setattr(sys, "argv", ["report.py", "--check"])
    with pytest.raises(SystemExit, match="differ from bench/results"):
        report.main()


def test_the_results_doc_and_the_readme_table_are_rendered_from_the_demo_record(results, tmp_path, monkeypatch):
    demo = json.loads((PROJECT / "bench" / "results" / "demo.json").read_text())
    readme = tmp_path / "README.md"
    readme.write_text("# project\n\n<!-- results -->\nold table\n<!-- /results -->\n\n## next\n")
    monkeypatch.setattr(report, "README", readme)
    monkeypatch.setattr(report, "RESULTS_DOC", tmp_path / "results.md")
    results.mkdir()
    (results / "demo.json").write_text(json.dumps(demo))
    report.main()
    text = readme.read_text()
    deployed = f"**{demo['metrics']['deployed']['it_ot_percent']:.1f} %**"
    assert "old table" not in text and text.startswith("# project\n\n<!-- results -->\n") and text.endswith(
        "<!-- /results -->\n\n## next\n")
    assert f"| **deployed** (D435 alone) | {deployed}" in text and f"commit `{demo['commit'][:12]}`" in text
    doc = report.RESULTS_DOC.read_text()
    l1 = demo["metrics"]["deployed"]["prediction_target"]["l1"]["median"]
    assert f"| **deployed** (a D435 alone: the LQ-only mask, where the model takes a mask) | {l1:.2f} [" in doc
    said = {"none": "the deployed chain denoises the whole frame", "box": "denoises the LQ-only mask's bounding box",
            "lq": "It leaves out"}  # what the LQ-only mask did in the deployed chain
    mask = demo["metrics"]["deployed"].get("mask", "lq")
    assert [key for key, sentence in said.items() if sentence in doc] == [mask]

    demo["metrics"]["deployed"]["it_ot_percent"] = 12.345  # a rerun that moved one figure: its cells move
    (results / "demo.json").write_text(json.dumps(demo))
    monkeypatch.setattr(sys, "argv", ["report.py", "--check"])
    with pytest.raises(SystemExit, match=r"results.md, .*README.md differ"):
        report.main()
    monkeypatch.setattr(sys, "argv", ["report.py"])
    report.main()
    assert "**12.3 %**" in readme.read_text() and "**12.3 %**" in report.RESULTS_DOC.read_text()
    assert "12.3 % on the test split (goal" not in readme.read_text()  # that goal met, it is not listed


def test_the_goals_the_deployed_chain_misses_are_named_with_their_figures():
    import results_doc

    metrics = json.loads((PROJECT / "bench" / "results" / "demo.json").read_text())["metrics"]
    metrics["deployed"]["it_ot_percent"], metrics["unseen"]["deployed"]["it_ot_percent"] = 49.0, 61.25
    metrics["regions"]["edge"]["it_ot_percent"]["deployed"] = 70.0
    metrics["deployed"]["prediction_target"]["l1_0_10"]["median"] = metrics["input_target"]["l1_0_10"]["median"] + 1
    text = results_doc.goals(metrics)
    assert "IT/OT 61.2 % on the unseen objects (goal ≤ 60 %)" in text and "IT/OT 49.0 %" not in text
    assert "edge band" not in text and "[0,10) mm bin's L1 of" in text and "mm on the test split (goal ≤" in text
    metrics["unseen"]["deployed"]["it_ot_percent"] = 59.0
    metrics["deployed"]["prediction_target"]["l1_0_10"]["median"] = 0.0
    for section in (metrics, metrics["unseen"]):
        section["ablations"]["fine_band_only"]["it_ot_percent"] = section["deployed"]["it_ot_percent"] + 25
        section["deployed"]["prediction_target"]["l1_0_10"]["median"] = 0.0
        for other in section["deployed"]["vs"].values():
            other["mse_diff_ci95"] = [-9.0, -1.0]
    assert results_doc.goals(metrics) == "The deployed chain meets the accuracy goals set for it."
    metrics["unseen"]["deployed"]["vs"]["bilateral"]["mse_diff_ci95"] = [-9.0, 2.5]
    metrics["ablations"]["fine_band_only"]["it_ot_percent"] = metrics["deployed"]["it_ot_percent"] + 19
    text = results_doc.goals(metrics)
    assert "intervals on the unseen objects whose upper end is not below 0 (against bilateral +2.5 mm²)" in text
    assert "19 IT/OT points below `fine_band_only` on the test split" in text and "unseen objects (goal ≥" not in text


def test_the_committed_docs_are_those_the_committed_records_give():
    stale = [str(path) for path, text in report.rendered().items() if path.read_text() != text]
    assert not stale, f"{stale}: rerun python bench/report.py"
