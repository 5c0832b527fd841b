"""Kedro project settings."""

import warnings

from kedro.config import OmegaConfigLoader

CONFIG_LOADER_CLASS = OmegaConfigLoader
CONFIG_LOADER_ARGS = {"base_env": "base", "default_run_env": "local"}

# Kedro 1.7 calls OmegaConf.register_new_resolver, which omegaconf 2.4 deprecates: the warning is
# Kedro's to fix and says nothing about this project, so runs stay quiet about it.
warnings.filterwarnings("ignore", message=r"register_new_resolver\(\) is deprecated", category=UserWarning)
