"""Frame pairs on disk: raw captures (.npz) and frame stores (zarr)."""

from depth_denoise.frames.raw import NpzFolder, RawFrames, RawPair, load_original_pair, load_raw_pair, save_raw_pair
from depth_denoise.frames.store import Frame, FrameStore, FrameStream, write_frame_store

__all__ = [
    "Frame",
    "FrameStore",
    "FrameStream",
    "NpzFolder",
    "RawFrames",
    "RawPair",
    "load_original_pair",
    "load_raw_pair",
    "save_raw_pair",
    "write_frame_store",
]
