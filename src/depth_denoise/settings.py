"""Kedro project settings."""

import warnings

from kedro.config import OmegaConfigLoader

CONFIG_LOADER_CLASS = OmegaConfigLoader
# parameters of an environment (conf/paper, conf/local) override single keys, not whole sections
CONFIG_LOADER_ARGS = {"base_env": "base", "default_run_env": "local", "merge_strategy": {"parameters": "soft"}}

# Kedro 1.7 calls OmegaConf.register_new_resolver, which omegaconf 2.4 deprecates: the warning is
# Kedro's to fix and says nothing about this project, so runs stay quiet about it.
warnings.filterwarnings("ignore", message=r"register_new_resolver\(\) is deprecated", category=UserWarning)

from depth_denoise.hooks import DataLockHooks, ErrorHooks, RemoteStoreHooks, SectionHooks, TrackingHooks  # noqa: E402

# pluggy calls the last registered first: remote stores are checked before the data lock is taken,
# and a run is tracked only once both are
HOOKS = (TrackingHooks(), SectionHooks(), DataLockHooks(), ErrorHooks(), RemoteStoreHooks())
