"""Kedro dataset for a folder of raw frame pairs (`data/01_raw/frames/<frame_id>.npz`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kedro.io import AbstractDataset

from depth_denoise.frames import RawFrames
from depth_denoise.files import NpzStream, write_npz_folder


class RawFramesDataset(AbstractDataset[NpzStream, RawFrames]):
    """Loads the folder as `RawFrames` (pairs read one at a time by whoever needs them); an
    absent or empty folder loads as no frames, and the stage that needs frames says so. Saving
    an `NpzStream` of pairs' arrays replaces the folder's content once every pair is written."""

    def __init__(self, path: str, metadata: dict[str, Any] | None = None) -> None:
        self._path = Path(path)
        self.metadata = metadata

    def load(self) -> RawFrames:
        return RawFrames(self._path)

    def save(self, data: NpzStream) -> None:
        write_npz_folder(self._path, data)

    def _exists(self) -> bool:
        return bool(RawFrames(self._path).frame_ids)

    def _describe(self) -> dict[str, Any]:
        return {"path": str(self._path)}
