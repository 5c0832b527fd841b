"""Split by source frame and augmentation in 3D (paper §Augmentation)."""

from depth_denoise.augmentation.augment import AugmentParams, Augmenter, augment_frame, sample_transform
from depth_denoise.augmentation.split import split_frame_ids

__all__ = ["AugmentParams", "Augmenter", "augment_frame", "sample_transform", "split_frame_ids"]
