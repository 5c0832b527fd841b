"""Kedro hooks of the project: frame stores at URLs reachable before anything runs, one run at
a time writes `data/` (a `DataLock` held for the run, stale partial stores cleaned first), the
failing node is remembered for `cli.run`'s one-line error, and an error about a stage's input
gets the command that remakes it."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from kedro.framework.hooks import hook_impl

from depth_denoise.config import base_sections
from depth_denoise.errors import InputError, StageInputError
from depth_denoise.frames.store import check_reachable, is_url
from depth_denoise.locks import DataLock, remove_stale_partials
from depth_denoise.params import did_you_mean
from depth_denoise.tracking import TrackingParams, end_run, flatten, git_commit, headline_figures, start_run

_failed: list[str] = []

#: the command that remakes the input of a `StageInputError`, by its stage
RERUN = {
    "dataset": "kedro run --pipeline=dataset",
    "split": "kedro run --pipeline=dataset --from-nodes=split",
    "augment": "kedro run --pipeline=dataset --from-nodes=augment",
    "train": "kedro run --pipeline=train",
}


def failed_node() -> str | None:
    """The name of the node whose error ended the run in this process, if one did."""
    return _failed[-1] if _failed else None


class ErrorHooks:
    """Records the failing node's name and adds the command that remakes a stage's input."""

    @hook_impl
    def on_node_error(self, error: Exception, node: Any) -> None:
        _failed.append(node.name)
        if isinstance(error, StageInputError):
            error.args = (with_rerun(error),)


def with_rerun(error: Exception) -> str:
    """The error's message, with the command that remakes the input of a `StageInputError`."""
    return f"{error}: rerun {RERUN[error.stage]}" if isinstance(error, StageInputError) else str(error)


class SectionHooks:
    """Refuses a top-level parameter section that conf/base does not define (a `--params
    foo.bar=1` or a parameters file's misspelt section), naming the closest known one. conf/base
    defines the sections the pipelines read (tests/test_config.py), and reading it needs no
    pipeline. It reads the parameters the catalog is given: `context.params`, read before the run
    names its pipelines, would make Kedro load them twice, validated against every pipeline first."""

    def __init__(self) -> None:
        self._conf = Path("conf")

    @hook_impl
    def after_context_created(self, context: Any) -> None:
        self._conf = Path(context.config_loader.conf_source)

    @hook_impl
    def after_catalog_created(self, parameters: dict[str, Any]) -> None:
        known = sorted(base_sections(self._conf))
        for section in parameters["parameters"]:
            if section not in known:
                raise InputError(f"parameter {section} is not known{did_you_mean(section, known)}")


class RemoteStoreHooks:
    """Before a run touches anything, checks that every frame store of its pipeline at an fsspec
    URL (`s3://bucket/...`) can be reached with the credentials of the environment."""

    @hook_impl
    def before_pipeline_run(self, pipeline: Any, catalog: Any) -> None:
        from depth_denoise.datasets import FrameStoreDataset

        for name in sorted(pipeline.datasets()):
            dataset = catalog.get(name)
            if isinstance(dataset, FrameStoreDataset) and is_url(dataset.filepath):
                check_reachable(str(dataset.filepath), name)


class DataLockHooks:
    """Holds `data/.lock` from the start of a run to its end, failed or not."""

    def __init__(self) -> None:
        self._lock: DataLock | None = None

    @hook_impl
    def before_pipeline_run(self, run_params: dict[str, Any]) -> None:
        data = Path(run_params.get("project_path") or ".") / "data"
        lock = DataLock(data)
        lock.acquire(" ".join(["kedro", *sys.argv[1:]]) if Path(sys.argv[0]).name == "kedro" else "kedro run")
        self._lock = lock
        remove_stale_partials(data)

    @hook_impl
    def after_pipeline_run(self) -> None:
        self._release()

    @hook_impl
    def on_pipeline_error(self) -> None:
        self._release()

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None


class TrackingHooks:
    """A `kedro run` that trains, searches or evaluates (its pipeline saves `TRACKED`) is one
    MLflow run (`tracking`): the parameters its pipeline reads (flattened), the commit, the ids of
    the frame stores it read, the training's and evaluation's figures, and its reports, model
    files and checkpoint as artifacts."""

    #: outputs that make a run tracked: the training's summary, the search's best, the evaluation
    TRACKED = frozenset({"model", "best_params", "metrics"})
    #: the files of a run's outputs kept as artifacts (and the trained checkpoint)
    ARTIFACTS = frozenset({".json", ".yml", ".csv", ".png"})

    def __init__(self) -> None:
        self._params = TrackingParams()
        self._project = Path(".")
        self._parameters: dict[str, Any] = {}
        self._run: Any = None

    @hook_impl
    def after_context_created(self, context: Any) -> None:
        self._project = Path(context.project_path)

    @hook_impl
    def after_catalog_created(self, parameters: dict[str, Any]) -> None:
        self._parameters = dict(parameters["parameters"])
        self._params = TrackingParams.from_project(self._parameters)

    @hook_impl
    def before_pipeline_run(self, run_params: dict[str, Any], pipeline: Any) -> None:
        if not self._params.enabled or not self.TRACKED & set(pipeline.all_outputs()):
            return
        name = "+".join(run_params.get("pipeline_names") or ["__default__"])
        tags = {"kedro.pipeline": name, "kedro.env": run_params.get("env") or "local",
                "mlflow.source.name": " ".join(["kedro", *sys.argv[1:]]) if Path(sys.argv[0]).name == "kedro"
                else "kedro run"}
        commit = git_commit(self._project)
        if commit:
            tags["mlflow.source.git.commit"] = commit
        self._run = start_run(self._params, self._project, name, tags)
        if self._run is not None:
            sections = sorted({input.removeprefix("params:").split(".")[0] for input in pipeline.all_inputs()
                               if input.startswith("params:")})
            self._run.log_params(flatten({section: self._parameters[section] for section in sections}))

    @hook_impl
    def after_node_run(self, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        if self._run is None:
            return
        from depth_denoise.frames import FrameStore

        # provenance: the id of every frame store the run read or wrote
        self._run.set_tags({f"store.{name}": value.store_id for name, value in {**inputs, **outputs}.items()
                            if isinstance(value, FrameStore)})
        if "model" in outputs:
            summary = outputs["model"]
            self._run.log_metrics({f"train/{key}": summary[key] for key in (
                "best_val_loss", "val_l1_mm", "test_l1_mm", "test_input_l1_mm", "train_seconds", "samples_per_s")})
            self._run.set_tags({"split": summary["split"]})
            self._run.log_artifact(inputs["models_dir"] / summary["checkpoint"], "06_models")
        if "best_params" in outputs:
            best = outputs["best_params"]
            self._run.log_metrics({"hpo/best_val_l1_mm": best["val_l1_mm"], "hpo/trials": best["trials"]})
        if "metrics" in outputs:
            self._run.log_metrics(headline_figures(outputs["metrics"]))

    @hook_impl
    def after_pipeline_run(self, pipeline: Any, catalog: Any) -> None:
        if self._run is None:
            return
        data = (self._project / "data").resolve()
        config = catalog.to_config()[0]  # by dataset: its type and arguments (memory datasets left out)
        files: set[Path] = set()
        for output in pipeline.all_outputs():
            entry = config.get(output, {})
            where = entry.get("filepath") or entry.get("path")
            path = Path(str(where)).resolve() if where else data
            if path.is_relative_to(data) and path != data and path.suffix != ".zarr":  # frame stores: by id
                files.update([path] if path.is_file() else (file for file in path.glob("*") if file.is_file()))
        for file in sorted(files):
            if file.suffix in self.ARTIFACTS:
                self._run.log_artifact(file, file.parent.relative_to(data).as_posix())
        self._close("FINISHED")

    @hook_impl
    def on_pipeline_error(self) -> None:
        if self._run is not None:
            self._close("FAILED")

    def _close(self, status: str) -> None:
        end_run(status)
        self._run = None
