"""Kedro datasets of the predict pipeline: LQ-only frames in, denoised frames out."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kedro.io import AbstractDataset

from depth_denoise.frames import NpzFolder
from depth_denoise.frames.lq import DenoisedStream, LqFrames, write_denoised


class LqFramesDataset(AbstractDataset[None, LqFrames]):
    """Loads a folder of LQ-only frames (`.npz` or PNG pairs) as `LqFrames`."""

    def __init__(self, path: str, metadata: dict[str, Any] | None = None) -> None:
        self._path = Path(path)
        self.metadata = metadata

    def load(self) -> LqFrames:
        return LqFrames(self._path)

    def save(self, data: None) -> None:
        raise NotImplementedError(f"{self._path}: LQ frames are recorded, not written by a pipeline")

    def _exists(self) -> bool:
        return bool(LqFrames(self._path).frame_ids)

    def _describe(self) -> dict[str, Any]:
        return {"path": str(self._path)}


class DenoisedFramesDataset(AbstractDataset[DenoisedStream, NpzFolder]):
    """Saves a `DenoisedStream` as `<id>.npz` and `<id>.png` files, the folder replaced once
    complete; loads the `.npz` files as an `NpzFolder`."""

    def __init__(self, path: str, metadata: dict[str, Any] | None = None) -> None:
        self._path = Path(path)
        self.metadata = metadata

    def load(self) -> NpzFolder:
        return NpzFolder(self._path)

    def save(self, data: DenoisedStream) -> None:
        write_denoised(self._path, data)

    def _exists(self) -> bool:
        return self._path.is_dir()

    def _describe(self) -> dict[str, Any]:
        return {"path": str(self._path)}
