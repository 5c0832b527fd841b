"""Functions the tests run in a stage's spawned workers: importable there, and cheap to import
(this file's imports are all a worker pays)."""

from depth_denoise.entry import exit_without_collecting


def exits_without_collecting() -> bool:
    """Whether this process called `entry.exit_without_collecting` (its cache holds the call)."""
    return exit_without_collecting.cache_info().currsize == 1
