"""Kedro dataset for a folder of raw frame pairs (`data/01_raw/frames/<frame_id>.npz`)."""

from __future__ import annotations

from depth_denoise.datasets.npz_folder_dataset import NpzFolderDataset
from depth_denoise.frames import RawFrames


class RawFramesDataset(NpzFolderDataset):
    """Loads the folder as `RawFrames` (pairs read and checked one at a time by whoever needs
    them); an absent or empty folder loads as no frames, and the stage that needs frames says so.
    Saving an `NpzStream` of pairs' arrays replaces the folder's content once all are written."""

    def load(self) -> RawFrames:  # type: ignore[override]
        return RawFrames(self._path)
