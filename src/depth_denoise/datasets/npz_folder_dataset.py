"""Kedro dataset for a folder of `<name>.npz` files (e.g. the simulated ground truth)."""

from __future__ import annotations

from depth_denoise.datasets.path_dataset import PathDataset
from depth_denoise.files import NpzStream, npz_names, write_npz_folder
from depth_denoise.frames import NpzFolder


class NpzFolderDataset(PathDataset[NpzStream, NpzFolder]):
    """Saves an `NpzStream` as the folder's whole content (atomically); loads an `NpzFolder`."""

    def load(self) -> NpzFolder:
        return NpzFolder(self._path)

    def save(self, data: NpzStream) -> None:
        write_npz_folder(self._path, data)

    def _exists(self) -> bool:
        return bool(npz_names(self._path))
