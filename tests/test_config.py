"""One configuration reader: conf/local and --env reach the `depth-denoise` command as they reach
`kedro run` (Kedro's OmegaConfigLoader with the project's soft merge)."""


import numpy as np
import pytest
from kedro.framework.project import pipelines

from depth_denoise.commands import main
from depth_denoise.config import base_sections, load_parameters
from depth_denoise.errors import InputError
from depth_denoise.tracking import TrackingParams
from tests.helpers import PROJECT, SMALL_RIG, bootstrap, lq_png_pair, trained_project


def test_conf_base_defines_the_sections_the_pipelines_read():
    """The section check (hooks.SectionHooks) knows conf/base's sections, not the pipelines'."""
    bootstrap()
    pipelines.set_requested(None)
    read = {name.removeprefix("params:").split(".")[0] for pipeline in pipelines.values()
            for name in pipeline.all_inputs() if name.startswith("params:")}
    assert base_sections(PROJECT / "conf") == set(load_parameters(PROJECT / "conf", env="base")) == read | {
        TrackingParams.SECTION}


def test_the_section_check_finds_the_files_kedro_reads_parameters_from(project):
    """A folder of parameters, a nested file and a JSON file count; a hidden file does not."""
    base = project / "conf" / "base"
    (base / "parameters").mkdir()
    (base / "parameters" / "extra.yml").write_text("extra: {a: 1}\n")
    (base / "nested").mkdir()
    (base / "nested" / "parameters_more.json").write_text('{"more": {"b": "${extra.a}"}}')
    (base / ".parameters_hidden.yml").write_text("hidden: {c: 1}\n")
    (base / "nested" / "notes.yml").write_text("notes: {d: 1}\n")
    sections = base_sections(project / "conf")
    assert sections == set(load_parameters(project / "conf", env="base"))
    assert {"extra", "more"} <= sections and not {"hidden", "notes"} & sections


def test_conf_local_overrides_single_keys_and_env_replaces_local(project):
    (project / "conf" / "local" / "parameters.yml").write_text("dataset: {lq_mask: {width_px: 320}}\n")
    (project / "conf" / "small").mkdir()
    (project / "conf" / "small" / "parameters.yml").write_text("rig: {lq: {width: 40, height: 30}}\n")
    local = load_parameters(project / "conf")
    assert local["dataset"]["lq_mask"]["width_px"] == 320 and local["dataset"]["lq_mask"]["voxel_m"] == 0.003
    small = load_parameters(project / "conf", env="small")
    assert small["rig"]["lq"]["width"] == 40 and small["rig"]["lq"]["fx"] == 1377.64  # soft merge
    assert small["dataset"]["lq_mask"]["width_px"] == 480  # conf/local is not read with another env
    with pytest.raises(InputError, match="--env nowhere: no folder"):
        load_parameters(project / "conf", env="nowhere")


def test_a_conf_local_override_and_env_reach_depth_denoise_predict(project, tmp_path, monkeypatch, capsys):
    trained_project(project)
    (project / "conf" / "local" / "parameters.yml").write_text("dataset: {lq_mask: {width_px: 320}}\n")
    (project / "conf" / "small").mkdir()
    (project / "conf" / "small" / "parameters.yml").write_text(SMALL_RIG)
    pairs = tmp_path / "pairs"
    lq_png_pair(pairs, "x")
    monkeypatch.chdir(project)
    with pytest.raises(SystemExit) as refused:  # conf/local's merged keys, then the frame's size
        main(["predict", str(pairs), "--out", str(tmp_path / "out")])
    assert refused.value.code == 1 and "x: the frame is 40x30 but the LQ camera" in capsys.readouterr().err
    assert main(["--env", "small", "predict", str(pairs), "--out", str(tmp_path / "out")]) == 0
    assert np.load(tmp_path / "out" / "x.npz")["depth"].shape == (30, 40)
