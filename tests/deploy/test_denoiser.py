"""Inference at the camera's resolution."""

import numpy as np
import pytest
import torch

from depth_denoise.deploy import Denoiser
from depth_denoise.errors import InputError
from depth_denoise.model.module import DenoiseModule
from tests.helpers import save_checkpoint


def checkpoint(tmp_path, correction_bias: float = 0.0, **hparams):
    """A checkpoint of an untrained model (a residual one's correction is zero), its output
    layer's bias set to `correction_bias` (metres)."""
    model = DenoiseModule(channels=4, **hparams)
    torch.nn.init.constant_(model.network.net.out.bias, correction_bias)
    return save_checkpoint(model, tmp_path / "model.ckpt")


def frame(height: int = 45, width: int = 61):
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (height, width, 3), dtype=np.uint8)
    depth = (600.0 + rng.normal(0.0, 5.0, (height, width))).astype(np.float32)
    mask = np.zeros((height, width), dtype=bool)
    mask[10:35, 15:50] = True
    depth[20, 30] = np.nan  # a hole inside the objects
    return rgb, depth, mask


def test_an_untrained_residual_model_gives_back_the_full_size_lq_depth(tmp_path):
    """Its correction starts at zero: at image scale 0.5 the LQ depth's full-size detail stays."""
    rgb, depth, mask = frame()
    out = Denoiser(checkpoint(tmp_path, residual=True), image_scale=0.5)(rgb, depth, mask)
    assert out.shape == depth.shape and out.dtype == np.float32
    inside = mask & np.isfinite(depth)
    np.testing.assert_allclose(out[inside], depth[inside], atol=1e-3)
    assert np.isnan(out[~mask]).all()
    assert abs(out[20, 30] - np.nanmean(depth[mask])) < 30.0  # the hole is filled near the objects' depth


def test_the_fine_band_is_shrunk_by_the_detail_threshold(tmp_path):
    """An untrained residual model, whose network returns its input: a threshold above the noise
    takes the full-size noise out of a flat surface, and keeps more of a depth step than the
    network's scale alone (an infinite threshold) does."""
    rgb, _, mask = frame()
    truth = np.full(mask.shape, 600.0, np.float32)
    truth[:, 33:] = 700.0  # a step inside the objects, between two of the network's pixels
    depth = truth + np.random.default_rng(1).normal(0.0, 3.0, truth.shape).astype(np.float32)
    model = checkpoint(tmp_path, residual=True)
    shrunk, smooth = (Denoiser(model, 0.5, detail_threshold_mm=t)(rgb, depth, mask) for t in (9.0, 1e6))
    flat, step = mask.copy(), mask.copy()
    flat[:, 30:36], step[:, :32], step[:, 35:] = False, False, False
    assert np.nanmean(np.abs(shrunk - truth)[flat]) < 0.5 * np.mean(np.abs(depth - truth)[flat])
    assert np.nanmean(np.abs(shrunk - truth)[step]) < 0.5 * np.nanmean(np.abs(smooth - truth)[step])
    with pytest.raises(InputError, match="train.detail_threshold_mm must be a number >= 0"):
        Denoiser(model, 0.5, detail_threshold_mm=-1.0)


def test_the_denoiser_of_a_summary_runs_its_detail_threshold(tmp_path):
    model = checkpoint(tmp_path, residual=True)
    summary = {"checkpoint": model.name, "image_scale": 0.5}
    assert Denoiser.from_summary({**summary, "detail_threshold_mm": 2.5}, tmp_path).detail_threshold_mm == 2.5
    assert Denoiser.from_summary(summary, tmp_path).detail_threshold_mm == 0.0  # an older model.json: the band kept


@pytest.mark.parametrize("scale", [0.5, 1.0])
def test_an_absolute_model_predicts_every_object_pixel(tmp_path, scale):
    rgb, depth, mask = frame()
    out = Denoiser(checkpoint(tmp_path, residual=False, relu_output=False), image_scale=scale)(rgb, depth, mask)
    assert out.shape == depth.shape and np.isfinite(out[mask]).all() and np.isnan(out[~mask]).all()


def test_the_ablations_take_the_network_or_the_fine_band_away(tmp_path):
    """`fine_band_only` is the chain with the network's correction zero: the same bytes as a
    model whose output layer gives 0; `network_no_band` leaves the fine band out."""
    rgb, depth, mask = frame()
    corrected = Denoiser(checkpoint(tmp_path / "a", correction_bias=0.01, residual=True), 0.5, detail_threshold_mm=2.0)
    zero = Denoiser(checkpoint(tmp_path / "b", residual=True), 0.5, detail_threshold_mm=2.0)
    band_only = corrected(rgb, depth, mask, ablation="fine_band_only")
    np.testing.assert_array_equal(band_only, zero(rgb, depth, mask))
    inside = mask & np.isfinite(depth)
    assert np.allclose(corrected(rgb, depth, mask)[inside] - band_only[inside], 10.0, atol=1e-3)  # +0.01 m
    no_band = corrected(rgb, depth, mask, ablation="network_no_band")
    assert np.allclose(no_band[inside], zero(rgb, depth, mask, ablation="network_no_band")[inside] + 10.0, atol=1e-3)
    assert np.std(no_band[inside]) < 0.5 * np.std(corrected(rgb, depth, mask)[inside])  # no full-size noise
    with pytest.raises(InputError, match="ablation fine_band_only needs a residual model"):
        Denoiser(checkpoint(tmp_path / "c", residual=False), 0.5)(rgb, depth, mask, ablation="fine_band_only")


def test_a_refined_model_runs_at_the_frames_size_and_its_ablations_take_its_head_away(tmp_path):
    """Untrained, the head adds nothing: the chain is its `no_refinement` ablation; a head whose
    output bias is 5 mm moves every object pixel by that; without color it is one error."""
    rgb, depth, mask = frame()
    path = checkpoint(tmp_path, residual=True, refine_channels=4, detail_threshold_mm=2.0)
    denoiser = Denoiser(path, 0.5)
    assert denoiser.ablations == ("fine_band_only", "network_no_band", "no_refinement")
    out = denoiser(rgb, depth, mask)
    assert out.shape == depth.shape and np.isnan(out[~mask]).all() and np.isfinite(out[mask]).all()
    np.testing.assert_array_equal(out, denoiser(rgb, depth, mask, ablation="no_refinement"))
    inside = mask & np.isfinite(depth)
    assert np.abs(out[inside] - depth[inside]).max() < 2.0 + 1e-3  # the LQ depth's detail, shrunk by 2 mm
    torch.nn.init.constant_(denoiser.network.head.out.bias, 0.5)  # in 10 mm units
    np.testing.assert_allclose(denoiser(rgb, depth, mask)[mask], out[mask] + 5.0, atol=1e-3)
    with pytest.raises(InputError, match="color image is none: this model reads RGB .* in its refinement head"):
        denoiser(None, depth, mask)
    with pytest.raises(InputError, match="no_refinement needs a refinement head"):
        Denoiser(checkpoint(tmp_path / "b", residual=True), 0.5)(rgb, depth, mask, ablation="no_refinement")


def test_a_refined_model_runs_its_full_size_part_on_the_mask_s_box_and_gives_the_whole_frame_s_depth(tmp_path):
    """Without a mask channel, given a mask, it denoises the mask's bounding box only (its
    full-size part sees that box `REACH_PX` wider): the same depth there as on the whole frame."""
    torch.manual_seed(0)
    model = DenoiseModule(channels=4, residual=True, refine_channels=4, detail_threshold_mm=2.0, mask_channel=False)
    torch.nn.init.normal_(model.network.net.out.weight, std=0.01)  # a coarse correction and a head that answer
    torch.nn.init.normal_(model.network.head.out.weight, std=0.1)
    denoiser = Denoiser(save_checkpoint(model, tmp_path / "model.ckpt"), 0.5)
    rgb, depth, _ = frame(90, 120)
    mask = np.zeros(depth.shape, bool)
    mask[40:60, 50:70] = True
    mask[45, 20] = True  # the box: rows 40-59, columns 20-69
    whole = denoiser(rgb, depth)
    assert np.isfinite(whole).all() and denoiser.uses_mask and not denoiser.needs_mask
    for ablation in (None, "no_refinement"):
        windowed = denoiser(rgb, depth, mask, ablation)
        box = np.isfinite(windowed)
        assert box.sum() == 20 * 50 and box[40:60, 20:70].all()
        reference = whole if ablation is None else denoiser(rgb, depth, None, ablation)
        np.testing.assert_allclose(windowed[box], reference[box], atol=1e-4)
    assert np.abs(windowed[box] - whole[box]).max() > 0.01  # the head's part differs from its ablation's
    assert np.isnan(denoiser(rgb, depth, np.zeros_like(mask))).all()


def test_a_checkpoint_of_the_design_before_the_head_loads_and_runs_as_it_did(tmp_path):
    """A checkpoint whose settings predate `refine_channels` is the coarse model with the fixed
    band; a model.json asking for a head of it names the mismatch in one line."""
    rgb, depth, mask = frame()
    new = checkpoint(tmp_path / "new", residual=True)
    old = torch.load(new, weights_only=False)
    for key in ("refine_channels", "detail_threshold_mm"):
        del old["hyper_parameters"][key]
    old["state_dict"] = {key.removeprefix("network."): value for key, value in old["state_dict"].items()}  # its layout
    (tmp_path / "old").mkdir()
    torch.save(old, tmp_path / "old" / "model.ckpt")
    before = Denoiser.from_summary({"checkpoint": "model.ckpt", "image_scale": 0.5, "detail_threshold_mm": 2.0,
                                    "hyperparameters": old["hyper_parameters"]}, tmp_path / "old")
    assert not before.network.refines and before.ablations == ("fine_band_only", "network_no_band")
    now = Denoiser(new, 0.5, detail_threshold_mm=2.0)
    np.testing.assert_array_equal(before(rgb, depth, mask), now(rgb, depth, mask))
    with pytest.raises(InputError, match="refine_channels is 0 but .*model.json says 8"):
        Denoiser.from_summary({"checkpoint": "model.ckpt", "image_scale": 0.5,
                               "hyperparameters": {"refine_channels": 8}}, tmp_path / "old")
