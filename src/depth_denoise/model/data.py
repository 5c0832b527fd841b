"""Training data: frame stores read lazily by worker processes (memory bounded by the batch)."""

from __future__ import annotations

import numpy as np
import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader, Dataset

from depth_denoise.errors import InputError
from depth_denoise.frames import FrameStore
from depth_denoise.geometry import rescale
from depth_denoise.model.inputs import network_input
from depth_denoise.model.params import TrainParams


class FrameDataset(Dataset):
    """Frames `ids` of a store as network samples: input (C,H,W), target and LQ depth (1,H,W) mm
    (NaN where missing) and mask (1,H,W) bool, all scaled by `image_scale`."""

    def __init__(self, store: FrameStore, ids: list[str], image_scale: float, depth_scale_mm: float,
                 valid_channel: bool, input_mask: str = "hq") -> None:
        if not store.has_mask:
            raise InputError(f"{store.path}: the frame store has no masks (train on the masked or augmented store)")
        if input_mask == "lq" and not store.has_lq_mask:
            raise InputError(f"{store.path}: no LQ-only masks for train.input_mask lq: rerun kedro run "
                             "--pipeline=dataset")
        unknown = sorted(set(ids) - set(store.frame_ids))
        if unknown:
            raise InputError(f"{store.path}: the split names frames the store does not hold: {', '.join(unknown[:5])}")
        if not ids:
            raise InputError(f"{store.path}: no frames to train or validate on")
        self.store = store
        self.indices = [store.index(frame_id) for frame_id in ids]
        self.image_scale, self.depth_scale_mm, self.valid_channel = image_scale, depth_scale_mm, valid_channel
        self.input_mask = input_mask

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, item: int) -> dict[str, torch.Tensor]:
        frame = self.store[self.indices[item]]
        scale = self.image_scale
        rgb, mask = rescale(frame.lq_rgb, scale), rescale(frame.mask, scale)
        lq, hq = rescale(frame.lq_depth, scale), rescale(frame.hq_depth, scale)
        channel = {"hq": mask, "lq": None if frame.lq_mask is None else rescale(frame.lq_mask, scale),
                   "none": None}[self.input_mask]
        return {  # the loss region stays the HQ-derived mask, whatever the network sees
            "input": torch.from_numpy(network_input(rgb, lq, channel, self.depth_scale_mm, self.valid_channel)),
            "lq_depth": torch.from_numpy(lq[None].astype(np.float32)),
            "target": torch.from_numpy(hq[None].astype(np.float32)),
            "mask": torch.from_numpy(mask[None]),
        }


class FrameDataModule(pl.LightningDataModule):
    """Training frames from the augmented store (all but empty masks), validation and test frames
    from the masked store by `split` (lists of source frame ids)."""

    def __init__(self, augmented: FrameStore, masked: FrameStore, split: dict[str, list[str]],
                 params: TrainParams) -> None:
        super().__init__()
        self.augmented, self.masked, self.split, self.params = augmented, masked, split, params

    def _dataset(self, store: FrameStore, ids: list[str]) -> FrameDataset:
        params = self.params
        return FrameDataset(store, ids, params.image_scale, params.model.depth_scale_mm, params.model.valid_channel,
                            params.input_mask)

    def setup(self, stage: str | None = None) -> None:
        self.train_set = self._dataset(self.augmented, self.augmented.usable_frame_ids)
        self.val_set = self._dataset(self.masked, self.split["val"])
        self.test_set = self._dataset(self.masked, self.split["test"])

    def _loader(self, dataset: FrameDataset, shuffle: bool) -> DataLoader:
        workers = self.params.loader_workers
        return DataLoader(dataset, batch_size=self.params.batch_size, shuffle=shuffle, num_workers=workers,
                          persistent_workers=workers > 0)

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_set, shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.val_set, shuffle=False)

    def test_dataloader(self) -> DataLoader:
        return self._loader(self.test_set, shuffle=False)
