"""Kedro dataset giving a node a folder of its own (e.g. data/06_models for Lightning)."""

from __future__ import annotations

from pathlib import Path

from depth_denoise.datasets.path_dataset import PathDataset


class FolderDataset(PathDataset[None, Path]):
    """Loads as the folder's absolute path (created when absent); a node writes into it itself."""

    def load(self) -> Path:
        self._path.mkdir(parents=True, exist_ok=True)
        return self._path.resolve()

    def save(self, data: None) -> None:
        raise NotImplementedError(f"{self._path}: a folder dataset is only loaded")

    def _exists(self) -> bool:
        return self._path.is_dir()
