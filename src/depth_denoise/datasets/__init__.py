"""Kedro datasets of our own; referenced in conf/base/catalog.yml."""

from depth_denoise.datasets.folder_dataset import FolderDataset
from depth_denoise.datasets.frame_store_dataset import FrameStoreDataset
from depth_denoise.datasets.lq_frames_dataset import DenoisedFramesDataset, LqFramesDataset
from depth_denoise.datasets.npz_folder_dataset import NpzFolderDataset
from depth_denoise.datasets.optional_dataset import OptionalDataset
from depth_denoise.datasets.raw_frames_dataset import RawFramesDataset

__all__ = ["DenoisedFramesDataset", "FolderDataset", "FrameStoreDataset", "LqFramesDataset", "NpzFolderDataset",
           "OptionalDataset", "RawFramesDataset"]
