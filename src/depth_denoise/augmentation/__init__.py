"""Split by source frame and augmentation in 3D (paper §Augmentation)."""

from depth_denoise.augmentation.augment import (
    Augmenter,
    AugmentParams,
    augment_frame,
    augment_store,
    augmented_id,
    prepare_source,
    sample_transform,
    source_id,
)
from depth_denoise.augmentation.split import SplitParams, split_frame_ids

__all__ = ["AugmentParams", "Augmenter", "SplitParams", "augment_frame", "augment_store", "augmented_id",
           "prepare_source", "sample_transform", "source_id", "split_frame_ids"]
