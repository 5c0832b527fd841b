"""Kedro project settings."""

from kedro.config import OmegaConfigLoader

from depth_denoise import config
from depth_denoise.hooks import DataLockHooks, ErrorHooks, RemoteStoreHooks, SectionHooks, TrackingHooks

# as the commands', benches' and tests' reader (config.py, which also quiets a warning of Kedro's)
CONFIG_LOADER_CLASS = OmegaConfigLoader
CONFIG_LOADER_ARGS = config.CONFIG_LOADER_ARGS

# pluggy calls the last registered first: remote stores are checked before the data lock is taken,
# and a run is tracked only once both are
HOOKS = (TrackingHooks(), SectionHooks(), DataLockHooks(), ErrorHooks(), RemoteStoreHooks())
