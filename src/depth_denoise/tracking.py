"""Experiment tracking with MLflow: one run per `kedro run` that trains or evaluates (opened by
`hooks.TrackingHooks`), the training's per-epoch losses through Lightning's `MLFlowLogger`, a
child run per hyperparameter trial.

Tracking never makes a run fail: a store that cannot be reached, or a call into it that fails,
is one warning line, and the rest of the run goes untracked (its figures stay in `data/`).
With `tracking.uri` null the store is an SQLite file in the project (`LOCAL_STORE`)."""

from __future__ import annotations

import logging
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, TypeVar

from depth_denoise.metrics_layout import GROUND_TRUTH_FULL, INPUT, TARGET_TRUSTED, methods
from depth_denoise.params import Section

logger = logging.getLogger(__name__)

T = TypeVar("T")

#: the project's own store (with `tracking.uri` null) and its artifacts, below the project's folder
LOCAL_STORE = Path("data") / "09_tracking" / "mlflow.db"
LOCAL_ARTIFACTS = Path("data") / "09_tracking" / "artifacts"
#: seconds to wait for a tracking server before a run goes on untracked
REACH_TIMEOUT_S = 5.0
#: MLflow's limits on the items of one `log_batch` call, by kind
_BATCH_LIMITS = {"params": 100, "metrics": 1000, "tags": 100}


@dataclass(frozen=True)
class TrackingParams(Section):
    """`tracking`: whether runs are tracked, the MLflow store (None: `LOCAL_STORE` in the project;
    an `http(s)://` tracking server or a database URL), and the experiment's name."""

    SECTION = "tracking"

    enabled: bool = True
    uri: str | None = None
    experiment: str = "depth_denoise"

    @classmethod
    def from_project(cls, parameters: Mapping[str, Any]) -> TrackingParams:
        """The section in the project's parameters (every section by name); its defaults where
        the project has none."""
        return cls.from_params(parameters.get(cls.SECTION) or {})

    def store(self, project: Path) -> str:
        """The tracking URI, the project's own SQLite file unless `uri` names one."""
        return self.uri or f"sqlite:///{(Path(project) / LOCAL_STORE).resolve()}"


@dataclass
class TrackedRun:
    """An open MLflow run: `store` and `run_id` (what Lightning's `MLFlowLogger` and child
    processes need), and logging calls that warn instead of raising. After one failure the run
    logs nothing more (`failed`)."""

    store: str
    run_id: str
    experiment_id: str
    failed: bool = False

    @cached_property
    def client(self) -> Any:
        """The run's `MlflowClient`, made on first use."""
        from mlflow import MlflowClient

        return MlflowClient(self.store)

    def attempt(self, what: str, call: Callable[[], T]) -> T | None:
        """`call()`, or None with one warning (the first failure only) when the store fails."""
        if self.failed:
            return None
        try:
            return call()
        except Exception as error:  # MLflow's, the HTTP client's and the database driver's errors alike
            self.failed = True
            logger.warning("tracking: %s failed (%s); the rest of this run is not tracked", what, _reason(error))
            return None

    def log_params(self, params: Mapping[str, Any]) -> None:
        """Parameters (flat names, values as text)."""
        from mlflow.entities import Param

        self._log_batch("logging parameters", "params", [Param(key, str(value)) for key, value in params.items()])

    def log_metrics(self, metrics: Mapping[str, float], step: int = 0) -> None:
        """Metrics at `step`."""
        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        self._log_batch("logging metrics", "metrics",
                        [Metric(key, float(value), now, step) for key, value in metrics.items()])

    def set_tags(self, tags: Mapping[str, Any]) -> None:
        """Tags (values as text)."""
        from mlflow.entities import RunTag

        self._log_batch("setting tags", "tags", [RunTag(key, str(value)) for key, value in tags.items()])

    def _log_batch(self, what: str, kind: str, items: Sequence[Any]) -> None:
        """`items` of `kind` (params, metrics or tags) in `log_batch` calls of MLflow's size; none
        for no items."""
        size = _BATCH_LIMITS[kind]
        for start in range(0, len(items), size):
            chunk = items[start:start + size]
            self.attempt(what, lambda chunk=chunk: self.client.log_batch(self.run_id, **{kind: chunk}))

    def log_artifact(self, path: Path, folder: str | None = None) -> None:
        """The file `path` as an artifact in `folder` of the run's artifacts."""
        self.attempt(f"storing {path}", lambda: self.client.log_artifact(self.run_id, str(path), folder))

    def child(self, name: str) -> TrackedRun | None:
        """A nested run (a hyperparameter trial), or None where the store failed."""
        from mlflow.utils.mlflow_tags import MLFLOW_PARENT_RUN_ID

        made = self.attempt("opening a child run", lambda: self.client.create_run(
            self.experiment_id, run_name=name, tags={MLFLOW_PARENT_RUN_ID: self.run_id}))
        return None if made is None else TrackedRun(self.store, made.info.run_id, self.experiment_id)

    def finish(self, status: str = "FINISHED") -> None:
        """Close the run: FINISHED, or FAILED where the run stopped on an error."""
        self.attempt("closing the run", lambda: self.client.set_terminated(self.run_id, status))


_active: list[TrackedRun] = []


def active_run() -> TrackedRun | None:
    """The run `TrackingHooks` opened for the `kedro run` in progress, if it is tracked."""
    return _active[-1] if _active else None


def start_run(params: TrackingParams, project: Path, name: str, tags: Mapping[str, str]) -> TrackedRun | None:
    """Open a run in `params.experiment` (made where missing) of the store, or None with one
    warning where the store cannot be reached. It becomes `active_run()` until `end_run`."""
    store = params.store(project)
    try:
        _check_reachable(store)
        from mlflow import MlflowClient

        client = MlflowClient(store)
        experiment = client.get_experiment_by_name(params.experiment)
        if experiment is None:
            local = None if params.uri else (Path(project) / LOCAL_ARTIFACTS).resolve().as_uri()
            experiment_id = client.create_experiment(params.experiment, artifact_location=local)
        else:
            experiment_id = experiment.experiment_id
        made = client.create_run(experiment_id, run_name=name, tags=dict(tags))
    except Exception as error:
        logger.warning("tracking: cannot reach the MLflow store %s (%s); this run is not tracked", store,
                       _reason(error))
        return None
    run = TrackedRun(store, made.info.run_id, experiment_id)
    _active.append(run)
    return run


def end_run(status: str) -> None:
    """Close `active_run()` with `status` (FINISHED or FAILED)."""
    if _active:
        _active.pop().finish(status)


def attach(params: TrackingParams, project: Path, run_id: str, file: Path, folder: str) -> None:
    """Store `file` in `folder` of the artifacts of the (finished) run `run_id`: what a command
    made later from the run's outputs, such as the exported model."""
    if params.enabled:
        run = TrackedRun(params.store(project), run_id, "")
        run.attempt("reaching the store", lambda: _check_reachable(run.store))
        run.log_artifact(file, folder)


#: the columns of `runs_table`: heading and the run's metric
RUN_COLUMNS = {"val loss": "train/best_val_loss", "test IT/OT %": "test/deployed/it_ot_percent",
               "unseen IT/OT %": "unseen/deployed/it_ot_percent"}


def runs_table(params: TrackingParams, project: Path, limit: int) -> str:
    """The experiment's newest `limit` top-level runs, one line each: id, start, pipeline, status,
    commit, the best validation loss and the deployed chain's IT/OT on the test and unseen splits."""
    from mlflow import MlflowClient

    store = params.store(project)
    if store.startswith("sqlite:///") and not Path(store.removeprefix("sqlite:///")).exists():
        return f"no runs yet: {store} does not exist (kedro run makes it)"
    _check_reachable(store)
    client = MlflowClient(store)
    experiment = client.get_experiment_by_name(params.experiment)
    runs = [] if experiment is None else client.search_runs(
        [experiment.experiment_id], filter_string="tags.`mlflow.parentRunId` IS NULL",
        order_by=["attributes.start_time DESC"], max_results=limit)
    if not runs:
        return f"no runs in experiment {params.experiment} of {store}"
    rows = [["run", "started", "pipeline", "status", "commit", *RUN_COLUMNS]]
    for run in runs:
        started = time.strftime("%Y-%m-%d %H:%M", time.localtime(run.info.start_time / 1000))
        figures = [f"{run.data.metrics[key]:.2f}" if key in run.data.metrics else "-" for key in RUN_COLUMNS.values()]
        rows.append([run.info.run_id[:8], started, run.data.tags.get("kedro.pipeline", "-"), run.info.status,
                     run.data.tags.get("mlflow.source.git.commit", "-")[:8], *figures])
    widths = [max(len(row[column]) for row in rows) for column in range(len(rows[0]))]
    return "\n".join("  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip()
                     for row in rows)


def _check_reachable(store: str) -> None:
    """Raise (quickly: `REACH_TIMEOUT_S`) where an HTTP tracking server does not answer; MLflow
    itself would retry for minutes."""
    if store.startswith(("http://", "https://")):
        import requests

        requests.get(f"{store.rstrip('/')}/health", timeout=REACH_TIMEOUT_S).raise_for_status()


def _reason(error: Exception) -> str:
    """The first line of an error's message."""
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def flatten(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested parameters as flat dotted names: {"train": {"model": {"channels": 8}}} →
    {"train.model.channels": 8}."""
    flat: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def git_commit(folder: Path) -> str | None:
    """The commit checked out in `folder` ("+" appended where files differ from it), or None
    outside a git work tree."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True, check=True).stdout

    try:
        commit = git("rev-parse", "HEAD").strip()
        return commit + ("+" if git("status", "--porcelain", "--untracked-files=no").strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return None


def headline_figures(metrics: Mapping[str, Any]) -> dict[str, float]:
    """The evaluation's headline figures from metrics.json, by split (test, unseen): the input's
    median L1 and mean MSE against the target; IT/OT (%) and median L1 (mm) of the prediction, the
    deployed chain, each baseline, ablation and the target's floor; the deployed chain's paired
    MSE differences; IT/OT on the trusted region (`<split>/trusted/<method>`) and against the
    truth over the whole true mask (`<split>/true_mask/<method>`, with the deployed chain's paired
    differences there) where measured; each with its 95 % interval (`_low`, `_high`)."""
    figures: dict[str, float] = {}
    for split, section in (("test", metrics), ("unseen", metrics.get("unseen"))):
        if not section:
            continue
        figures[f"{split}/input/l1_median_mm"] = section["input_target"]["l1"]["median"]
        figures[f"{split}/input/mse_mean_mm2"] = section["input_target"]["mse"]["mean"]
        for name, figure in methods(section).items():
            if name != INPUT:
                _with_interval(figures, f"{split}/{name}/it_ot_percent", figure["it_ot_percent"], figure["it_ot_ci95"])
                _with_interval(figures, f"{split}/{name}/l1_median_mm", figure["l1"]["median"], figure["l1"]["ci95"])
        for reference, prefix in ((TARGET_TRUSTED, "trusted"), (GROUND_TRUTH_FULL, "true_mask")):
            if reference in section:
                for name, figure in methods(section, reference).items():
                    if name != INPUT:
                        _with_interval(figures, f"{split}/{prefix}/{name}/it_ot_percent", figure["it_ot_percent"],
                                       figure["it_ot_ci95"])
        for prefix, deployed in ((split, section.get("deployed", {})),
                                 (f"{split}/true_mask", section.get(GROUND_TRUTH_FULL, {}).get("deployed", {}))):
            for name, paired in deployed.get("vs", {}).items():
                _with_interval(figures, f"{prefix}/deployed/vs/{name}/mse_diff_mean_mm2", paired["mse_diff_mean"],
                               paired["mse_diff_ci95"])
    return figures


def _with_interval(figures: dict[str, float], name: str, value: float, interval: list[float]) -> None:
    figures[name] = value
    figures[f"{name}_low"], figures[f"{name}_high"] = interval
