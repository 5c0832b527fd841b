"""Functions the tests run in a stage's pool workers: importable there, and cheap to import
(this file's imports are all a worker pays)."""

import sys

from depth_denoise.entry import exit_without_collecting
from depth_denoise.parallel import STAGE_MODULES


def exits_without_collecting() -> bool:
    """Whether this process called `entry.exit_without_collecting` (its cache holds the call)."""
    return exit_without_collecting.cache_info().currsize == 1


def stages_imported() -> bool:
    """Whether this process has imported every module of `parallel.STAGE_MODULES`."""
    return set(STAGE_MODULES) <= set(sys.modules)
