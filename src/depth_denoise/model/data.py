"""Training data: frame stores read lazily by worker processes (memory bounded by the batch)."""

from __future__ import annotations

import numpy as np
import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader, Dataset

from depth_denoise.augmentation import Augmenter
from depth_denoise.errors import InputError, StageInputError
from depth_denoise.frames import Frame, FrameStore
from depth_denoise.geometry import resize, trusted_region
from depth_denoise.model.inputs import network_input
from depth_denoise.model.params import TrainParams


class FrameDataset(Dataset):
    """Frames `ids` of a store as network samples: input (C,h,w) at the network's `shape` (h,w);
    target and LQ depth (1,H,W) mm (NaN where missing) and mask (1,H,W) bool, at `shape` too, or,
    for a model with a refinement head, at `full_shape` (H,W) beside its input `full` (C',H,W).
    The mask is the loss region: the HQ-derived mask (`loss_region` paper) or `trusted_region`."""

    def __init__(self, store: FrameStore, ids: list[str], shape: tuple[int, int], depth_scale_mm: float,
                 valid_channel: bool, input_mask: str = "hq", full_shape: tuple[int, int] | None = None,
                 loss_region: str = "paper") -> None:
        if not store.has_mask:
            raise InputError(f"{store.path}: the frame store has no masks (train on the masked or augmented store)")
        if input_mask == "lq" and not store.has_lq_mask:
            raise StageInputError(f"{store.path}: no LQ-only masks for train.input_mask lq", "dataset")
        if loss_region == "trusted" and not store.has_hq_mask:
            raise StageInputError(f"{store.path}: no HQ-derived masks before refinement (hq_mask) for "
                                  "train.loss_region trusted", "dataset")
        unknown = sorted(set(ids) - set(store.frame_ids))
        if unknown:
            raise InputError(f"{store.path}: the split names frames the store does not hold: {', '.join(unknown[:5])}")
        if not ids:
            raise InputError(f"{store.path}: no frames to train or validate on")
        largest = full_shape or shape
        if any(have < want for have, want in zip(store.lq_camera.shape, largest, strict=True)):
            raise StageInputError(f"{store.path}: its {store.lq_camera.width}x{store.lq_camera.height} frames are "
                                  f"smaller than the training's {largest[1]}x{largest[0]} samples (train.image_scale, "
                                  "or a refinement head's camera size, above the scale the store was augmented at)",
                                  "augment")
        self.store = store
        self.indices = [store.index(frame_id) for frame_id in ids]
        self.shape, self.depth_scale_mm, self.valid_channel = shape, depth_scale_mm, valid_channel
        self.full_shape, self.loss_region = full_shape, loss_region
        self.input_mask = input_mask

    def __len__(self) -> int:
        return len(self.indices)

    def frame(self, item: int) -> Frame:
        """Sample `item`'s frame, at the store's scale."""
        return self.store.read(self.indices[item], native=False)

    def _network_input(self, frame: Frame, shape: tuple[int, int], valid_channel: bool) -> tuple[np.ndarray, ...]:
        """(network input (C,h,w), LQ depth (h,w) mm) of `frame` resized to `shape`."""
        lq = resize(frame.lq_depth, shape)
        channel = {"hq": frame.mask, "lq": frame.lq_mask, "none": None}[self.input_mask]
        channel = None if channel is None else resize(channel, shape)
        return network_input(resize(frame.lq_rgb, shape), lq, channel, self.depth_scale_mm, valid_channel), lq

    def __getitem__(self, item: int) -> dict[str, torch.Tensor]:
        frame = self.frame(item)
        x, lq = self._network_input(frame, self.shape, self.valid_channel)
        sample, shape = {"input": torch.from_numpy(x)}, self.shape
        if self.full_shape is not None:  # the loss at the frame's size, beside the head's input
            full, lq = self._network_input(frame, self.full_shape, False)
            sample["full"], shape = torch.from_numpy(full), self.full_shape
        region = trusted_region(frame.hq_mask, frame.hq_depth) if self.loss_region == "trusted" else frame.mask
        return sample | {  # the loss region, whatever mask the network sees
            "lq_depth": torch.from_numpy(lq[None].astype(np.float32)),
            "target": torch.from_numpy(resize(frame.hq_depth, shape)[None].astype(np.float32)),
            "mask": torch.from_numpy(resize(region, shape)[None]),
        }


class AugmentingDataset(FrameDataset):
    """The training pairs `ids` of a masked store and K random motions of each, drawn by
    `augmenter` as they are read (train.online_augmentation): the samples of the stored
    augmentations, without the store."""

    def __init__(self, augmenter: Augmenter, ids: list[str], shape: tuple[int, int], depth_scale_mm: float,
                 valid_channel: bool, input_mask: str = "hq", full_shape: tuple[int, int] | None = None,
                 loss_region: str = "paper") -> None:
        super().__init__(augmenter.store, ids, shape, depth_scale_mm, valid_channel, input_mask, full_shape,
                         loss_region)
        self.augmenter, self.tasks = augmenter, augmenter.tasks(ids)

    def __len__(self) -> int:
        return len(self.tasks)

    def frame(self, item: int) -> Frame:
        return self.augmenter(self.tasks[item])[0]


class FrameDataModule(pl.LightningDataModule):
    """Training frames from the augmented store (all but empty masks), or drawn from the masked
    store's training pairs as the augment stage would have (train.online_augmentation);
    validation and test frames from the masked store by `split` (lists of source frame ids)."""

    def __init__(self, augmented: FrameStore, masked: FrameStore, split: dict[str, list[str]],
                 params: TrainParams) -> None:
        super().__init__()
        self.augmented, self.masked, self.split, self.params = augmented, masked, split, params

    def setup(self, stage: str | None = None) -> None:
        params = self.params
        camera = self.masked.lq_camera  # the augmented store may be there already
        full_shape = camera.shape if params.model.refine_channels else None
        sample = (camera.scaled(params.image_scale).shape, params.model.depth_scale_mm, params.model.valid_channel,
                  params.input_mask, full_shape, params.loss_region)
        if params.online_augmentation:
            self.train_set = AugmentingDataset(Augmenter.from_store(self.augmented, self.masked), self.split["train"],
                                               *sample)
        else:
            self.train_set = FrameDataset(self.augmented, self.augmented.usable_frame_ids, *sample)
        self.val_set = FrameDataset(self.masked, self.split["val"], *sample)
        self.test_set = FrameDataset(self.masked, self.split["test"], *sample)

    def _loader(self, dataset: FrameDataset, shuffle: bool) -> DataLoader:
        workers = self.params.loader_workers
        return DataLoader(dataset, batch_size=self.params.batch_size, shuffle=shuffle, num_workers=workers,
                          persistent_workers=workers > 0, pin_memory=torch.cuda.is_available())  # page-locked for a GPU

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_set, shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.val_set, shuffle=False)

    def test_dataloader(self) -> DataLoader:
        return self._loader(self.test_set, shuffle=False)
