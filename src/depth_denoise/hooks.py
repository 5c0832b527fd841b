"""Kedro hooks of the project: frame stores at URLs reachable before anything runs, one run at
a time writes `data/` (a `DataLock` held for the run, stale partial stores cleaned first), the
failing node is remembered for `cli.run`'s one-line error, and an error about a stage's input
gets the command that remakes it."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from kedro.framework.hooks import hook_impl

from depth_denoise.errors import InputError, StageInputError
from depth_denoise.frames.store import check_reachable, is_url
from depth_denoise.locks import DataLock, remove_stale_partials
from depth_denoise.params import did_you_mean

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
    """Refuses a top-level parameter section that no pipeline reads (a `--params foo.bar=1` or a
    parameters file's misspelt section), naming the closest known one."""

    @hook_impl
    def after_context_created(self, context: Any) -> None:
        from kedro.framework.project import pipelines

        known = sorted({name.removeprefix("params:").split(".")[0] for pipeline in pipelines.values()
                        for name in pipeline.all_inputs() if name.startswith("params:")})
        for section in context.params:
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
