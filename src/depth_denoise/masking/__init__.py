"""Object masks in point-cloud space (paper §Masking): support plane, region growing, DBSCAN."""

from depth_denoise.masking.mask import FrameMasker, MaskParams, mask_store, object_mask
from depth_denoise.masking.region_growing import region_growing

__all__ = ["FrameMasker", "MaskParams", "mask_store", "object_mask", "region_growing"]
