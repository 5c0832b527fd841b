"""The project's configuration read as `kedro run` reads it: Kedro's `OmegaConfigLoader` with the
settings of `settings.py` (conf/base, then the run environment, conf/local by default, merged
key by key over it). The `depth-denoise` command, the benchmarks and the tests use it, so a
`conf/local` override or `--env paper` reaches them as it reaches the pipelines."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import fsspec
import yaml
from kedro.config import OmegaConfigLoader

from depth_denoise.errors import InputError

#: the loader's arguments (settings.py gives them to Kedro): parameters of an environment
#: (conf/paper, conf/local) override single keys, not whole sections
CONFIG_LOADER_ARGS = {"base_env": "base", "default_run_env": "local", "merge_strategy": {"parameters": "soft"}}

# Kedro 1.7 calls OmegaConf.register_new_resolver, which omegaconf 2.4 deprecates: the warning is
# Kedro's to fix and says nothing about this project, so runs and commands stay quiet about it.
warnings.filterwarnings("ignore", message=r"register_new_resolver\(\) is deprecated", category=UserWarning)


def load_parameters(conf: Path = Path("conf"), env: str | None = None) -> dict[str, Any]:
    """Every parameter section of the project whose configuration folder is `conf`, for the
    environment `env` (None: conf/local, as `kedro run` without `--env`)."""
    if not (conf / "base").is_dir():
        raise InputError(f"{conf / 'base'} not found: run depth-denoise in the project's folder")
    if env is not None and not (conf / env).is_dir():
        raise InputError(f"--env {env}: no folder {conf / env}")
    loader = OmegaConfigLoader(conf_source=str(conf), env=env, **CONFIG_LOADER_ARGS)
    return dict(loader["parameters"])


def base_sections(conf: Path) -> set[str]:
    """The parameter sections conf/base (in the configuration folder `conf`) defines: the top-level
    keys of the files Kedro reads parameters from there (its patterns, globbed as Kedro globs
    them), hidden ones left out as Kedro leaves them; parsed as plain YAML, not resolved (about
    0.01 s here, `load_parameters` 0.1 s)."""
    base, local = conf.resolve() / "base", fsspec.filesystem("file")
    patterns = OmegaConfigLoader(conf_source=str(conf), env="base", **CONFIG_LOADER_ARGS).config_patterns["parameters"]
    files = {Path(found) for pattern in patterns for found in local.glob(f"{base.as_posix()}/{pattern}")}
    files = {path for path in files if path.is_file() and path.suffix in (".yml", ".yaml", ".json")
             and not any(part.startswith(".") for part in path.relative_to(base).parts)}
    return {key for path in files for key in yaml.load(path.read_text(), Loader=yaml.CSafeLoader) or {}}
