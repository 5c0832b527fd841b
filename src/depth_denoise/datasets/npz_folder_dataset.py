"""Kedro dataset for a folder of `<name>.npz` files (e.g. the simulated ground truth)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from kedro.io import AbstractDataset

from depth_denoise.files import NpzStream, npz_names, write_npz_folder


class NpzFolder:
    """The `.npz` files of a folder by name, each loaded when asked for."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)

    @property
    def names(self) -> list[str]:
        return npz_names(self.folder)

    def load(self, name: str) -> dict[str, np.ndarray]:
        with np.load(self.folder / f"{name}.npz") as npz:
            return {key: npz[key] for key in npz.files}


class NpzFolderDataset(AbstractDataset[NpzStream, NpzFolder]):
    """Saves an `NpzStream` as the folder's whole content (atomically); loads an `NpzFolder`."""

    def __init__(self, path: str, metadata: dict[str, Any] | None = None) -> None:
        self._path = Path(path)
        self.metadata = metadata

    def load(self) -> NpzFolder:
        return NpzFolder(self._path)

    def save(self, data: NpzStream) -> None:
        write_npz_folder(self._path, data)

    def _exists(self) -> bool:
        return bool(npz_names(self._path))

    def _describe(self) -> dict[str, Any]:
        return {"path": str(self._path)}
