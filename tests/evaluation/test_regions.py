"""The edge band: within 2 px of a depth edge of the aligned HQ or of the mask's border."""

import numpy as np

from depth_denoise.evaluation.regions import edge_band


def test_the_band_follows_the_masks_border_two_pixels_each_side():
    depth = np.full((40, 40), 800.0, np.float32)
    mask = np.zeros((40, 40), bool)
    mask[10:30, 10:30] = True
    band = edge_band(depth, mask)
    assert band[20, 8:12].all() and not band[20, 7] and not band[20, 12]  # columns 8-9 out, 10-11 in
    assert not band[15:25, 15:25].any()  # the interior


def test_a_depth_step_is_an_edge_and_a_slope_is_not():
    columns = np.arange(40, dtype=np.float32)
    depth = np.tile(800.0 + 5.0 * columns, (40, 1))  # 5 mm per pixel: a slanted surface
    depth[:, 20:] += 50.0  # a step of 50 mm between columns 19 and 20
    depth[5, 5] = np.nan  # a pixel without depth
    band = edge_band(depth, np.ones((40, 40), bool))
    assert band[20, 18:22].all() and not band[20, 17] and not band[20, 22]
    assert band[5, 3:8].all() and not band[5, 9]
    assert not band[30, 6:16].any()


def test_the_trusted_region_keeps_the_unrefined_masks_edges_and_drops_a_competing_surface_pixel():
    """Two surfaces compete for the pixels of an occlusion edge in the alignment's z-buffer: a
    pixel there whose depth is either surface's (or a mix) has neighbours of both and leaves the
    trusted region, while the mask's own border, on one surface, stays."""
    from depth_denoise.geometry import trusted_region

    depth = np.full((30, 30), 900.0, np.float32)  # the table
    depth[8:22, 8:22] = 700.0  # an object in front of it
    depth[15, 22] = 800.0  # a mixed pixel just outside the object: a competing surface
    hq_mask = np.zeros((30, 30), bool)
    hq_mask[8:22, 8:23] = True  # the HQ-derived mask before refinement holds it
    depth[12, 12] = np.nan  # a pixel the HQ camera did not measure
    trusted = trusted_region(hq_mask, depth)
    assert not trusted[15, 22] and not trusted[15, 21]  # the mixed pixel and its neighbour on the object
    assert not trusted[12, 12] and trusted[12, 10]  # no depth, but a hole is no edge
    assert not trusted[8, 15] and trusted[9, 15] and trusted[15, 15]  # an occlusion edge goes, a pixel in stays
    assert not trusted[~hq_mask].any()
