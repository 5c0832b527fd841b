"""The exported network gives what the PyTorch module gives."""

import threading
from concurrent.futures import Future
from pathlib import Path

import numpy as np
import pytest
import torch

from depth_denoise.deploy import Denoiser
from depth_denoise.deploy.export import export
from depth_denoise.errors import InputError
from depth_denoise.geometry import Camera
from depth_denoise.model.module import DenoiseModule
from tests.helpers import made_once, save_checkpoint

CAMERA = Camera(width=96, height=64, fx=80.0, fy=80.0, cx=48.0, cy=32.0)


def _exported(tmp_path_factory: pytest.TempPathFactory, refine_channels: int,
              mask_channel: bool = True) -> tuple[Path, Path, Path]:
    """A residual model's checkpoint with a head of `refine_channels` (0: none; a correction that
    is not zero, a head that is not the fixed chain) and its ONNX and TorchScript exports, made
    once per run for every test worker (an export takes seconds); ONNX exported into a folder."""
    with made_once(tmp_path_factory, f"exported_{refine_channels}_{mask_channel}") as (folder, make):
        checkpoint, models = folder / "best.ckpt", folder / "models"
        if make:
            models.mkdir(parents=True)
            torch.manual_seed(0)
            module = DenoiseModule(channels=4, residual=True, refine_channels=refine_channels, detail_threshold_mm=2.0,
                                   mask_channel=mask_channel)
            torch.nn.init.normal_(module.network.net.out.weight, std=0.01)
            if refine_channels:
                torch.nn.init.normal_(module.network.head.out.weight, std=0.1)
            save_checkpoint(module, checkpoint)
            network = Denoiser(checkpoint, 0.5).network
            export(network, CAMERA, 0.5, models, "onnx")
            export(network, CAMERA, 0.5, folder / "denoiser.pt", "torchscript")
    return checkpoint, models / "denoiser.onnx", folder / "denoiser.pt"


def _frame(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A random RGB (H,W,3) uint8 and depth (H,W) mm about 700 of CAMERA's size."""
    rng = np.random.default_rng(seed)
    return (rng.integers(0, 255, (*CAMERA.shape, 3), dtype=np.uint8),
            (700 + rng.normal(0, 5, CAMERA.shape)).astype(np.float32))


@pytest.mark.parametrize("refine_channels, mask_channel", [(0, True), (4, False)])
def test_onnx_and_torchscript_agree_with_pytorch_within_a_hundredth_of_a_millimetre(tmp_path_factory, refine_channels,
                                                                                   mask_channel):
    """The coarse model given the mask, and one with a refinement head and no mask channel, as
    conf/base trains (three inputs: the network's, the full-size one of a window of the frame, and
    that window; exported for windows of any size)."""
    checkpoint, onnx, script = _exported(tmp_path_factory, refine_channels, mask_channel)
    torch_chain = Denoiser(checkpoint, 0.5)
    network = torch_chain.network
    rgb, depth = _frame(0)
    onnx_chain = Denoiser(checkpoint, 0.5, backend="onnx", exported=onnx)
    one_thread = Denoiser(checkpoint, 0.5, backend="onnx", exported=onnx, threads=1)
    sessions = (one_thread._session, one_thread._coarse_session) if refine_channels else (one_thread._session,)
    assert [session.get_session_options().intra_op_num_threads for session in sessions] == [1] * len(sessions)
    for rows, columns in ((slice(10, 50), slice(20, 80)), (slice(25, 35), slice(40, 47))):  # two windows' sizes
        mask = np.zeros(CAMERA.shape, bool)
        mask[rows, columns] = True
        reference, exported_depth = (chain(rgb, depth, mask) for chain in (torch_chain, onnx_chain))
        inside = np.isfinite(reference)
        assert inside.sum() == mask.sum() and np.abs(reference[inside] - depth[inside]).max() > 0.01  # it corrects
        assert np.abs(exported_depth[inside] - reference[inside]).max() < 0.01
        np.testing.assert_allclose(one_thread(rgb, depth, mask), exported_depth, atol=1e-4)
    traced, channels = torch.jit.load(str(script)), network.net.inc[0].in_channels  # 5 with the mask, 4 without
    for top, left, height, width in ((0, 0, *CAMERA.shape), (10, 20, 30, 40)):
        x = (torch.rand(1, channels, 32, 48),) + ((torch.rand(1, channels, height, width),
                                                   torch.tensor([top, left, *CAMERA.shape])) if network.refines else ())
        np.testing.assert_allclose(traced(*x).detach().numpy(), network(*x).detach().numpy(), atol=1e-4)


def test_onnxruntime_runs_a_refined_model_s_coarse_part_before_it_waits_for_the_mask(tmp_path_factory):
    """Without a mask channel the coarse part (cut from the exported file) does not read the
    mask: given the mask's `Future`, the chain runs it first, on one thread fewer, and gives the
    depth it gives with the mask at hand, the same as PyTorch's (which waits for the mask)."""
    checkpoint, onnx, _ = _exported(tmp_path_factory, 4, mask_channel=False)
    rgb, depth = _frame(1)
    mask = np.zeros(CAMERA.shape, bool)
    mask[10:50, 20:80] = True
    chain = Denoiser(checkpoint, 0.5, backend="onnx", exported=onnx, threads=2)
    assert [session.get_session_options().intra_op_num_threads
            for session in (chain._coarse_session, chain._session)] == [1, 2]
    pending, done_at_coarse, coarse = Future(), [], chain._coarse

    def give_mask():
        if not pending.done():
            pending.set_result(mask)

    def recorded(x):
        done_at_coarse.append(pending.done())
        give_mask()
        return coarse(x)

    late = threading.Timer(5.0, give_mask)  # were it waited for first

    chain._coarse = recorded
    late.start()
    try:
        given_later = chain(rgb, depth, pending)
    finally:
        late.cancel()
    del chain._coarse
    assert done_at_coarse == [False]
    np.testing.assert_array_equal(given_later, chain(rgb, depth, mask))
    reference = Denoiser(checkpoint, 0.5)(rgb, depth, mask)
    assert np.isfinite(reference).sum() == mask.sum() and np.nanmax(np.abs(given_later - reference)) < 0.01


def test_an_exported_file_of_another_model_or_version_is_refused_naming_it(tmp_path_factory, tmp_path):
    """A refined model's Denoiser given an export with the coarse model's one input (as an older
    version, without the window, also differs) says which inputs it expected; one with the inputs
    but only the depth as output (before the coarse terms were outputs too), which outputs."""
    import onnx

    checkpoint, exported, _ = _exported(tmp_path_factory, 4, mask_channel=False)
    with pytest.raises(InputError, match="denoiser.onnx: its inputs are input but this model's are input, full, "
                                         "window .* export it again"):
        Denoiser(checkpoint, 0.5, backend="onnx", exported=_exported(tmp_path_factory, 0)[1])
    older = onnx.load(str(exported))
    del older.graph.output[1:]
    onnx.save(older, tmp_path / "older.onnx")
    with pytest.raises(InputError, match="older.onnx: its outputs are depth but this model's are depth, base, "
                                         "correction .* export it again"):
        Denoiser(checkpoint, 0.5, backend="onnx", exported=tmp_path / "older.onnx")


def test_the_exported_model_is_one_file_that_loads_from_anywhere(tmp_path_factory, tmp_path):
    import shutil

    import onnxruntime

    checkpoint, written, _ = _exported(tmp_path_factory, 0)
    assert written == checkpoint.parent / "models" / "denoiser.onnx"  # given a folder: the file inside it
    assert [p.name for p in written.parent.iterdir()] == ["denoiser.onnx"]  # no data file, no temporary
    moved = Path(shutil.copy(written, tmp_path / "copy.onnx"))
    session = onnxruntime.InferenceSession(str(moved), providers=["CPUExecutionProvider"])
    depth = session.run(None, {"input": np.zeros((1, 5, 32, 48), np.float32)})[0]
    assert depth.shape == (1, 1, 32, 48)
    (tmp_path / "a_file").write_text("")  # a path that cannot be written, whoever runs the test
    with pytest.raises(InputError, match="a_file/denoiser.onnx: cannot write the exported model"):
        export(Denoiser(checkpoint, 0.5).network, CAMERA, 0.5, tmp_path / "a_file" / "denoiser.onnx", "onnx")
