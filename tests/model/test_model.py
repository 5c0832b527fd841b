import numpy as np
import pytest
import torch

from depth_denoise.frames import Frame, FrameStore, FrameStream, write_frame_store
from depth_denoise.geometry import Camera
from depth_denoise.model.data import FrameDataset
from depth_denoise.model.losses import masked_loss
from depth_denoise.model.module import DenoiseModule
from depth_denoise.model.network import load_network
from depth_denoise.model.unet import UNet
from tests.helpers import save_checkpoint


@pytest.mark.parametrize(("height", "width"), [(37, 53), (48, 64), (17, 31)])
@pytest.mark.parametrize("bilinear", [True, False])
def test_output_has_the_input_size_odd_sizes_included(height, width, bilinear):
    net = UNet(in_channels=5, channels=4, bilinear=bilinear)
    assert net(torch.rand(2, 5, height, width)).shape == (2, 1, height, width)


@pytest.mark.parametrize("kind", ["l1", "l2", "huber"])
def test_loss_ignores_pixels_outside_the_mask_and_without_a_target(kind):
    rng = np.random.default_rng(0)
    prediction = torch.tensor(rng.uniform(400, 900, (2, 1, 8, 8)), dtype=torch.float32)
    target = prediction + torch.tensor(rng.normal(0, 5, (2, 1, 8, 8)), dtype=torch.float32)
    target[0, 0, 0, :4] = float("nan")
    mask = torch.tensor(rng.random((2, 1, 8, 8)) < 0.6)
    before = masked_loss(prediction, target, mask, kind)
    changed_prediction, changed_target = prediction.clone(), target.clone()
    changed_prediction[~mask] += 1000.0
    changed_target[~mask] = -5.0
    changed_prediction[0, 0, 0, :4] += 333.0  # where the target has no depth
    assert masked_loss(changed_prediction, changed_target, mask, kind) == pytest.approx(before.item())
    inside = mask.clone()
    inside[0, 0, 0, :4] = False
    changed_prediction[inside] += 10.0
    assert masked_loss(changed_prediction, changed_target, mask, kind) > before


def test_l1_is_the_mean_absolute_error_of_eq_4():
    prediction, target = torch.tensor([[[[1.0, 2.0], [3.0, 4.0]]]]), torch.tensor([[[[2.0, 2.0], [1.0, float("nan")]]]])
    mask = torch.tensor([[[[True, True], [True, True]]]])
    assert masked_loss(prediction, target, mask, "l1").item() == pytest.approx((1 + 0 + 2) / 3)
    with pytest.raises(ValueError, match="train.model.loss must be l1, l2 or huber"):
        masked_loss(prediction, target, mask, "l3")


def batch(seed: int = 0) -> dict[str, torch.Tensor]:
    rng = np.random.default_rng(seed)
    target = torch.tensor(rng.uniform(600, 800, (2, 1, 24, 32)), dtype=torch.float32)
    lq = target + torch.tensor(rng.normal(0, 8, target.shape), dtype=torch.float32)
    mask = torch.ones_like(target, dtype=torch.bool)
    rgb = torch.rand(2, 3, 24, 32)
    return {"input": torch.cat([rgb, lq / 1000.0, mask.float()], dim=1), "lq_depth": lq, "target": target, "mask": mask}


@pytest.mark.parametrize("residual", [True, False])
def test_a_few_steps_overfit_a_fixed_tiny_batch(residual):
    torch.manual_seed(0)
    model = DenoiseModule(channels=8, residual=residual, optimizer="adam", learning_rate=3e-3)
    optimizer = model.configure_optimizers()["optimizer"]
    data = batch()
    first = None
    for _ in range(100):
        loss = masked_loss(model(data["input"]), data["target"], data["mask"], "l1")
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        first = first if first is not None else loss.item()
    # absolute depth starts ~700 mm off; a residual starts at the noise (~6 mm) and learns it
    assert loss.item() < (0.8 if residual else 0.1) * first


def test_a_bounded_correction_saturates_at_max_correction_mm_and_an_unbounded_one_does_not():
    torch.manual_seed(0)
    unbounded = DenoiseModule(channels=4, residual=True).network.eval()
    bounded = DenoiseModule(channels=4, residual=True, max_correction_mm=5.0).network.eval()
    bounded.load_state_dict(unbounded.state_dict())
    torch.nn.init.constant_(unbounded.net.out.bias, 0.05)  # the UNet says: 50 mm farther everywhere
    torch.nn.init.constant_(bounded.net.out.bias, 0.05)
    x = batch()["input"]
    lq = x[:, 3:4] * 1000.0
    with torch.no_grad():
        torch.testing.assert_close(unbounded(x) - lq, torch.full_like(lq, 50.0), rtol=0, atol=1e-3)
        moved = bounded(x) - lq
    assert 4.99 < moved.min() and moved.max() <= 5.0 + 1e-3  # 5 tanh(50 / 5)
    torch.nn.init.constant_(bounded.net.out.bias, 0.0005)  # 0.5 mm: well inside the bound, nearly as given
    with torch.no_grad():
        torch.testing.assert_close(bounded(x) - lq, torch.full_like(lq, 5.0 * np.tanh(0.1)), rtol=0, atol=1e-3)


def test_a_bounded_correction_needs_a_residual_model():
    from depth_denoise.model.params import ModelParams
    from tests.helpers import parameters

    with pytest.raises(ValueError, match="train.model.max_correction_mm 20.0 needs train.model.residual true"):
        ModelParams.from_params({**parameters("train")["model"], "residual": False, "max_correction_mm": 20.0,
                                 "refine_channels": 0})
    with pytest.raises(ValueError, match="train.model.max_correction_mm must be a number > 0 or null"):
        ModelParams.from_params({**parameters("train")["model"], "max_correction_mm": 0})


def channel_ratios(out: torch.Tensor, given: torch.Tensor, skip: int) -> torch.Tensor:
    """(3 out, 3 in, pixels): each output RGB channel over each given one, `skip` border rows and
    columns left out."""
    return out[:3, skip:, skip:].flatten(1)[:, None] / given[:3, skip:, skip:].flatten(1)[None]


def test_color_jitter_permutes_and_scales_each_samples_rgb_alike_in_both_inputs_and_keeps_the_rest():
    from depth_denoise.model.module import jitter_colors

    torch.manual_seed(0)
    x = torch.rand(6, 5, 4, 4) * 0.5  # RGB in [0, 0.5]: gains up to 1.5 stay below the clamp
    x[:, :3, 0, 0] = 0.0  # a blanked pixel
    full = torch.nn.functional.interpolate(x, scale_factor=2.0)
    jittered = jitter_colors({"input": x, "full": full, "target": torch.zeros(1)}, 0.5)
    assert set(jittered) == {"input", "full"}
    for key, value in (("input", x), ("full", full)):
        torch.testing.assert_close(jittered[key][:, 3:], value[:, 3:], rtol=0, atol=0)  # depth and mask kept
        assert (jittered[key][:, :3, 0, 0] == 0).all()
    for sample in range(6):  # each output channel is one input channel times a gain in [0.5, 1.5]
        constant = channel_ratios(jittered["input"][sample], x[sample], 1).std(dim=2) < 1e-5
        assert (constant.sum(dim=1) == 1).all() and (constant.sum(dim=0) == 1).all()  # a permutation
        gains = channel_ratios(jittered["input"][sample], x[sample], 1).mean(dim=2)[constant]
        assert ((gains >= 0.5) & (gains <= 1.5)).all()
        full_gains = channel_ratios(jittered["full"][sample], full[sample], 2).mean(dim=2)[constant]
        torch.testing.assert_close(full_gains, gains)  # the full input alike
    assert not torch.equal(jittered["input"][:, :3], x[:, :3])
    torch.manual_seed(0)
    torch.rand(6, 5, 4, 4)
    again = jitter_colors({"input": x, "full": full}, 0.5)
    torch.testing.assert_close(again["input"], jittered["input"], rtol=0, atol=0)  # seeded: the same draw


def test_color_jitter_is_a_fraction():
    from depth_denoise.model.params import ModelParams
    from tests.helpers import parameters

    with pytest.raises(ValueError, match="train.model.color_jitter must be a number"):
        ModelParams.from_params({**parameters("train")["model"], "color_jitter": 1.5})


def test_a_reloaded_checkpoint_predicts_identically(tmp_path):
    model = DenoiseModule(channels=4, residual=False)
    save_checkpoint(model, tmp_path / "model.ckpt")
    reloaded, hyperparameters = load_network(tmp_path / "model.ckpt")  # by torch alone: no Lightning
    model.eval()
    x = batch()["input"]
    with torch.no_grad():
        torch.testing.assert_close(model(x), reloaded(x), rtol=0, atol=0)
    assert reloaded.channels == 4 and hyperparameters == dict(model.hparams)


def test_a_checkpoint_of_another_architecture_is_refused(tmp_path):
    torch.save({"state_dict": {"conv.weight": torch.zeros(1)}, "hyper_parameters": {"channels": 4}},
               tmp_path / "other.ckpt")
    with pytest.raises(ValueError, match="not a depth_denoise checkpoint of this architecture"):
        load_network(tmp_path / "other.ckpt")


def test_the_dataset_refuses_unknown_frames_and_unmasked_stores(tmp_path):
    camera = Camera(width=8, height=6, fx=5.0, fy=5.0, cx=4.0, cy=3.0)
    frame = Frame(lq_rgb=np.zeros((6, 8, 3), np.uint8), lq_depth=np.ones((6, 8), np.float32),
                  hq_rgb=np.zeros((6, 8, 3), np.uint8), hq_depth=np.ones((6, 8), np.float32))
    write_frame_store(tmp_path / "plain.zarr", FrameStream(["a"], camera, np.eye(4), iter([frame])))
    with pytest.raises(ValueError, match="has no masks"):
        FrameDataset(FrameStore(tmp_path / "plain.zarr"), ["a"], (6, 8), 1000.0, False)
    masked = Frame(**{**frame.arrays(), "mask": np.ones((6, 8), bool)})
    write_frame_store(tmp_path / "masked.zarr", FrameStream(["a"], camera, np.eye(4), iter([masked]), with_mask=True))
    with pytest.raises(ValueError, match="names frames the store does not hold: b"):
        FrameDataset(FrameStore(tmp_path / "masked.zarr"), ["a", "b"], (6, 8), 1000.0, False)
    sample = FrameDataset(FrameStore(tmp_path / "masked.zarr"), ["a"], (6, 8), 1000.0, True)[0]
    assert sample["input"].shape == (6, 6, 8) and sample["target"].shape == (1, 6, 8)
    assert FrameDataset(FrameStore(tmp_path / "masked.zarr"), ["a"], (3, 4), 1000.0, False)[0]["target"].shape \
        == (1, 3, 4)  # a store above the network's scale is resized to it
    with pytest.raises(ValueError, match="smaller than the training's 16x12 samples .*augmented at") as small:
        FrameDataset(FrameStore(tmp_path / "masked.zarr"), ["a"], (12, 16), 1000.0, False)
    assert small.value.stage == "augment"
    with pytest.raises(ValueError, match="smaller than the training's 16x12 samples .*refinement head"):
        FrameDataset(FrameStore(tmp_path / "masked.zarr"), ["a"], (3, 4), 1000.0, False, full_shape=(12, 16))
    with pytest.raises(ValueError, match="no HQ-derived masks before refinement .* train.loss_region trusted") as old:
        FrameDataset(FrameStore(tmp_path / "masked.zarr"), ["a"], (6, 8), 1000.0, False, loss_region="trusted")
    assert old.value.stage == "dataset"
    with pytest.raises(FileNotFoundError, match="no frame store"):
        FrameStore(tmp_path / "absent.zarr")


def test_one_batch_of_training_and_validation_runs_through_lightning(tmp_path):
    """Lightning's fast_dev_run on CPU: the data module, the module's steps and its optimizer."""
    import pytorch_lightning as pl

    from depth_denoise.model.data import FrameDataModule
    from depth_denoise.model.params import TrainParams
    from tests.helpers import parameters

    camera = Camera(width=32, height=24, fx=30.0, fy=30.0, cx=16.0, cy=12.0)
    rng = np.random.default_rng(0)
    frames = []
    for _ in range(3):
        depth = rng.uniform(600, 800, camera.shape).astype(np.float32)
        frames.append(Frame(lq_rgb=rng.integers(0, 255, (*camera.shape, 3), dtype=np.uint8), lq_depth=depth + 5,
                            hq_rgb=np.zeros((*camera.shape, 3), np.uint8), hq_depth=depth,
                            mask=np.ones(camera.shape, bool)))
    ids = ["a", "b", "c"]
    write_frame_store(tmp_path / "masked.zarr", FrameStream(ids, camera, np.eye(4), iter(frames), with_mask=True))
    store = FrameStore(tmp_path / "masked.zarr")
    train = parameters("train")
    params = TrainParams.from_params({**train, "batch_size": 2, "loader_workers": 0, "image_scale": 1.0,
                                      "loss_region": "paper", "model": {**train["model"], "channels": 4}})
    data = FrameDataModule(store, store, {"train": ids, "val": ["a"], "test": ["b"]}, params)
    module = DenoiseModule(**params.model.arguments(), mask_channel=params.mask_channel)
    before = [p.detach().clone() for p in module.parameters()]
    trainer = pl.Trainer(fast_dev_run=True, accelerator="cpu", logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, enable_model_summary=False)
    trainer.fit(module, datamodule=data)
    assert trainer.callback_metrics["train/loss"].isfinite()
    assert any(not torch.equal(a, b) for a, b in zip(before, module.parameters(), strict=True))


def test_downscaling_is_centred_for_color_depth_and_mask():
    from depth_denoise.geometry import rescale

    cols = np.tile(np.arange(8, dtype=np.float32), (6, 1))
    depth = 500.0 + cols  # a ramp along u: a centred 2x2 area mean is the value between the columns
    np.testing.assert_allclose(rescale(depth, 0.5)[0], 500.0 + np.array([0.5, 2.5, 4.5, 6.5]))
    holes = depth.copy()
    holes[0:2, 0] = np.nan  # half of the first block missing: the mean of its valid half
    holes[0:2, 2:4] = np.nan
    holes[0, 4] = np.nan
    small = rescale(holes, 0.5)
    assert small[0, 0] == 501.0 and small[0, 2] == np.float32((500 + 4 + 500 + 5 + 500 + 5) / 3)
    assert np.isnan(small[0, 1])  # no valid pixel at all
    mask = np.zeros((6, 8), bool)
    mask[:, :3] = True
    assert rescale(mask, 0.5)[0].tolist() == [True, True, False, False]  # half or more of the area
    rgb = np.zeros((6, 8, 3), np.uint8)
    rgb[:, 1::2] = 200
    assert (rescale(rgb, 0.5) == 100).all()


def test_the_trusted_loss_region_and_a_refinement_heads_full_size_samples(tmp_path):
    """With train.loss_region trusted the loss mask is the unrefined HQ mask less the aligned HQ's
    depth steps, written to and read from a real store; a head's samples come at the store's size
    with the network's input at its scale beside them."""
    from depth_denoise.geometry import trusted_region

    camera = Camera(width=16, height=12, fx=10.0, fy=10.0, cx=8.0, cy=6.0)
    hq = np.full((12, 16), 900.0, np.float32)
    hq[3:9, 4:12] = 700.0
    hq_mask = np.zeros((12, 16), bool)
    hq_mask[3:9, 4:13] = True
    frame = Frame(lq_rgb=np.zeros((12, 16, 3), np.uint8), lq_depth=hq + 3.0, hq_rgb=np.zeros((12, 16, 3), np.uint8),
                  hq_depth=hq, mask=refined_mask(hq_mask), hq_mask=hq_mask)
    write_frame_store(tmp_path / "masked.zarr", FrameStream(["a"], camera, np.eye(4), iter([frame]), with_mask=True,
                                                            with_hq_mask=True))
    store = FrameStore(tmp_path / "masked.zarr")
    assert store.has_hq_mask
    paper = FrameDataset(store, ["a"], (12, 16), 1000.0, False)[0]["mask"][0].numpy()
    trusted = FrameDataset(store, ["a"], (12, 16), 1000.0, False, loss_region="trusted")[0]["mask"][0].numpy()
    np.testing.assert_array_equal(paper, frame.mask)
    np.testing.assert_array_equal(trusted, trusted_region(hq_mask, hq))
    assert trusted[4, 12] is np.False_ and trusted[5, 6]  # the step's pixels out, the object's inside in
    sample = FrameDataset(store, ["a"], (6, 8), 1000.0, False, full_shape=(12, 16))[0]
    assert sample["input"].shape == (5, 6, 8) and sample["full"].shape == (5, 12, 16)
    assert sample["target"].shape == sample["mask"].shape == (1, 12, 16)


def refined_mask(hq_mask: np.ndarray) -> np.ndarray:
    """A refined mask: the HQ mask less its last column (the LQ refinement's cut)."""
    refined = hq_mask.copy()
    refined[:, 12] = False
    return refined
