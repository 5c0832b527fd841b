"""The project's configuration read as `kedro run` reads it: Kedro's `OmegaConfigLoader` with the
settings of `settings.py` (conf/base, then the run environment, conf/local by default, merged
key by key over it). The `depth-denoise` command, the benchmarks and the tests use it, so a
`conf/local` override or `--env paper` reaches them as it reaches the pipelines."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kedro.config import OmegaConfigLoader

from depth_denoise.errors import InputError
from depth_denoise.settings import CONFIG_LOADER_ARGS


def load_parameters(conf: Path = Path("conf"), env: str | None = None) -> dict[str, Any]:
    """Every parameter section of the project whose configuration folder is `conf`, for the
    environment `env` (None: conf/local, as `kedro run` without `--env`)."""
    if not (conf / "base").is_dir():
        raise InputError(f"{conf / 'base'} not found: run depth-denoise in the project's folder")
    if env is not None and not (conf / env).is_dir():
        raise InputError(f"--env {env}: no folder {conf / env}")
    loader = OmegaConfigLoader(conf_source=str(conf), env=env, **CONFIG_LOADER_ARGS)
    return dict(loader["parameters"])
