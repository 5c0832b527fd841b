"""The refinement head at the camera's resolution: it learns the edge the coarse network cannot see."""

import numpy as np
import pytest
import torch

from depth_denoise.errors import InputError
from depth_denoise.model.losses import masked_loss
from depth_denoise.model.module import DenoiseModule
from depth_denoise.model.params import ModelParams
from depth_denoise.model.refine import upsample

HEIGHT, WIDTH, SCALE = 48, 96, 0.25
NEAR, FAR, FATTENING_PX = 600.0, 680.0, 2


def step_edge(columns: list[int], seed: int) -> dict[str, torch.Tensor]:
    """A batch of frames with a vertical step from NEAR (left, red) to FAR (right, blue) mm at
    each of `columns`; the LQ depth's foreground spreads FATTENING_PX past it (a stereo
    matcher's edge fattening) and has 1 mm noise."""
    rng = np.random.default_rng(seed)
    u = np.arange(WIDTH)[None, :]
    truth = np.stack([np.where(u < c, NEAR, FAR).repeat(HEIGHT, 0) for c in columns]).astype(np.float32)
    lq = np.stack([np.where(u < c + FATTENING_PX, NEAR, FAR).repeat(HEIGHT, 0) for c in columns])
    lq = (lq + rng.normal(0, 1.0, lq.shape)).astype(np.float32)
    rgb = np.stack([np.stack([truth_k == NEAR, np.zeros_like(truth_k, bool), truth_k == FAR])
                    for truth_k in truth]).astype(np.float32)
    ones = np.ones_like(truth)[:, None]
    full = torch.from_numpy(np.concatenate([rgb, lq[:, None] / 1000.0, ones], axis=1))
    small = torch.nn.functional.interpolate(full, scale_factor=SCALE, mode="area")
    small[:, 4] = 1.0
    return {"input": small, "full": full, "target": torch.from_numpy(truth[:, None]),
            "mask": torch.ones(len(columns), 1, HEIGHT, WIDTH, dtype=torch.bool)}


def test_the_head_sharpens_a_step_edge_the_coarse_network_cannot_reach():
    """Trained on steps at random columns, the head brings the error within 3 px of an unseen step
    below half of the chain without it (the coarse network and the soft-thresholded band)."""
    torch.manual_seed(0)
    model = DenoiseModule(channels=4, residual=True, optimizer="adam", learning_rate=3e-3, refine_channels=8,
                          detail_threshold_mm=6.0)
    optimizer = model.configure_optimizers()["optimizer"]
    rng = np.random.default_rng(0)
    for step in range(150):
        data = step_edge(list(rng.integers(20, 76, 4)), seed=step)
        loss = masked_loss(model(data["input"], data["full"]), data["target"], data["mask"], "l1")
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    model.eval()
    column = 49
    data = step_edge([column], seed=1000)
    with torch.no_grad():
        refined = model(data["input"], data["full"])
        coarse = model.network.refined(data["input"], data["full"], ("correction", "band"))
    edge = slice(column - 3, column + FATTENING_PX + 3)
    refined_error = (refined - data["target"])[..., edge].abs().mean().item()
    coarse_error = (coarse - data["target"])[..., edge].abs().mean().item()
    assert coarse_error > 10.0  # the fattened edge passes the threshold: the fixed chain keeps it
    assert refined_error < 0.5 * coarse_error


def test_an_untrained_head_is_the_fixed_chain():
    """Its output layer starts at zero: the refined model is the coarse network's chain."""
    model = DenoiseModule(channels=4, residual=True, refine_channels=4, detail_threshold_mm=6.0).eval()
    data = step_edge([41], seed=0)
    with torch.no_grad():
        torch.testing.assert_close(model(data["input"], data["full"]),
                                   model.network.refined(data["input"], data["full"], ("correction", "band")))


@pytest.mark.parametrize("frame", [(48, 96), (270, 480), (67, 101)])
def test_the_upsampling_of_a_window_is_the_whole_frame_s_there(frame):
    """`upsample` with a window (the deployed chain's, and the exported graph's) gives what
    `F.interpolate` gives the whole frame at that window's pixels, at the frame's sides too."""
    torch.manual_seed(0)
    small = (round(frame[0] * SCALE), round(frame[1] * SCALE))
    values = torch.rand(2, 3, *small)
    whole = upsample(values, frame)
    for top, left, height, width in ((0, 0, *frame), (5, 7, 20, 31), (frame[0] - 9, frame[1] - 13, 9, 13)):
        window = torch.tensor([top, left, *frame])
        torch.testing.assert_close(upsample(values, (height, width), window),
                                   whole[..., top:top + height, left:left + width], rtol=0, atol=1e-5)


def test_a_refined_model_without_its_full_size_input_is_refused():
    model = DenoiseModule(channels=4, residual=True, refine_channels=4)
    with pytest.raises(InputError, match="refinement head .* full-size input"):
        model(step_edge([41], seed=0)["input"])


def test_a_head_needs_a_residual_model():
    values = {"channels": 8, "bilinear": True, "input_skips": True, "relu_output": True, "valid_channel": False,
              "residual": False, "loss": "l1", "optimizer": "adam", "learning_rate": 1e-3, "lr_patience": 3,
              "depth_scale_mm": 1000.0, "refine_channels": 8, "refine_loss": "l2"}
    with pytest.raises(InputError, match="train.model.refine_channels 8 needs train.model.residual true"):
        ModelParams.from_params(values)
    assert ModelParams.from_params({**values, "refine_channels": 0}).refine_channels == 0


def test_the_head_trained_on_its_region_s_windows_gets_the_loss_and_gradients_of_the_whole_frame():
    """Training runs the head only around the loss region (`RefineHead.within`): inside the region
    its output, and so the loss and every weight's gradient, are the whole frame's."""
    torch.manual_seed(0)
    model = DenoiseModule(channels=4, residual=True, refine_channels=4, detail_threshold_mm=6.0)
    torch.nn.init.normal_(model.network.head.out.weight, std=0.1)  # not the zero start: a head that answers
    data = step_edge([30, 60], seed=0)
    region = torch.zeros_like(data["mask"])
    region[0, :, 5:20, 10:40] = True  # one box near the top, one reaching the image's right side
    region[1, :, 30:44, 70:96] = True
    losses, gradients = [], []
    for within in (False, True):
        model.zero_grad()
        terms = model.network.refined_terms(data["input"], data["full"], region=region if within else None)
        loss = masked_loss(model.network.output(sum(terms.values())), data["target"], region, "l2")
        loss.backward()
        losses.append(loss.detach())
        gradients.append([p.grad.clone() for p in model.network.head.parameters()])
        if within:
            assert (terms["head"][~region] != 0).any() and (terms["head"][0, :, 40:] == 0).all()  # its box only
    torch.testing.assert_close(losses[1], losses[0])
    for windowed, whole in zip(*gradients, strict=True):
        torch.testing.assert_close(windowed, whole, rtol=1e-4, atol=1e-7)
