"""Kedro dataset for the zarr frame stores (`data/02_aligned/frames.zarr` and later stages)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kedro.io import AbstractDataset

from depth_denoise.frames import FrameStore, FrameStream, write_frame_store
from depth_denoise.frames.store import store_exists, store_location


class FrameStoreDataset(AbstractDataset[FrameStream, FrameStore]):
    """Saves a `FrameStream` frame by frame (atomically replacing the store); loads a lazy
    `FrameStore`."""

    def __init__(self, filepath: str, metadata: dict[str, Any] | None = None) -> None:
        self._filepath = store_location(filepath)  # a local path or an fsspec URL (s3://...)
        self.metadata = metadata

    @property
    def filepath(self) -> Path | str:
        """The store's local path or fsspec URL."""
        return self._filepath

    def load(self) -> FrameStore:
        return FrameStore(self._filepath)

    def save(self, data: FrameStream) -> None:
        write_frame_store(self._filepath, data)

    def _exists(self) -> bool:
        return store_exists(self._filepath)

    def _describe(self) -> dict[str, Any]:
        return {"filepath": str(self._filepath)}
