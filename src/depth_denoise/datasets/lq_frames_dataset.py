"""Kedro datasets of the predict pipeline: LQ-only frames in, denoised frames out."""

from __future__ import annotations

from depth_denoise.datasets.path_dataset import PathDataset
from depth_denoise.frames import NpzFolder
from depth_denoise.frames.lq import DenoisedStream, LqFrames, write_denoised


class LqFramesDataset(PathDataset[None, LqFrames]):
    """Loads a folder of LQ-only frames (`.npz` or PNG pairs) as `LqFrames`."""

    def load(self) -> LqFrames:
        return LqFrames(self._path)

    def save(self, data: None) -> None:
        raise NotImplementedError(f"{self._path}: LQ frames are recorded, not written by a pipeline")

    def _exists(self) -> bool:
        return bool(LqFrames(self._path).frame_ids)


class DenoisedFramesDataset(PathDataset[DenoisedStream, NpzFolder]):
    """Saves a `DenoisedStream` as `<id>.npz` and `<id>.png` files, the folder replaced once
    complete; loads the `.npz` files as an `NpzFolder`."""

    def load(self) -> NpzFolder:
        return NpzFolder(self._path)

    def save(self, data: DenoisedStream) -> None:
        write_denoised(self._path, data)

    def _exists(self) -> bool:
        return self._path.is_dir()
