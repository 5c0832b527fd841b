"""Object masks in point-cloud space (paper §Masking): support plane, region growing, DBSCAN."""

from depth_denoise.masking.lq_mask import LqMaskParams, lq_object_mask
from depth_denoise.masking.mask import MaskParams, object_mask
from depth_denoise.masking.region_growing import region_growing
from depth_denoise.masking.stage import FrameMasker, mask_store

__all__ = ["FrameMasker", "LqMaskParams", "MaskParams", "lq_object_mask", "mask_store", "object_mask",
           "region_growing"]
