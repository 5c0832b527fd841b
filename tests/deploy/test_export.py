"""The exported network gives what the PyTorch module gives."""

from pathlib import Path

import numpy as np
import pytest
import torch

from depth_denoise.deploy import Denoiser
from depth_denoise.deploy.export import export
from depth_denoise.errors import InputError
from depth_denoise.geometry import Camera
from depth_denoise.model.module import DenoiseModule
from tests.helpers import save_checkpoint

CAMERA = Camera(width=96, height=64, fx=80.0, fy=80.0, cx=48.0, cy=32.0)


@pytest.mark.parametrize("refine_channels", [0, 4])
def test_onnx_and_torchscript_agree_with_pytorch_within_a_hundredth_of_a_millimetre(tmp_path, refine_channels):
    """The coarse model, and one with a refinement head (three inputs: the network's, the
    full-size one of a window of the frame, and that window; exported for windows of any size)."""
    torch.manual_seed(0)
    module = DenoiseModule(channels=4, residual=True, refine_channels=refine_channels, detail_threshold_mm=2.0)
    torch.nn.init.normal_(module.network.net.out.weight, std=0.01)  # a correction that is not zero
    if refine_channels:
        torch.nn.init.normal_(module.network.head.out.weight, std=0.1)
    save_checkpoint(module, tmp_path / "best.ckpt")
    onnx = export(Denoiser(tmp_path / "best.ckpt", 0.5).network, CAMERA, 0.5, tmp_path / "denoiser.onnx", "onnx")
    script = export(Denoiser(tmp_path / "best.ckpt", 0.5).network, CAMERA, 0.5, tmp_path / "denoiser.pt",
                    "torchscript")
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (*CAMERA.shape, 3), dtype=np.uint8)
    depth = (700 + rng.normal(0, 5, CAMERA.shape)).astype(np.float32)
    onnx_chain = Denoiser(tmp_path / "best.ckpt", 0.5, backend="onnx", exported=onnx)
    for rows, columns in ((slice(10, 50), slice(20, 80)), (slice(25, 35), slice(40, 47))):  # two windows' sizes
        mask = np.zeros(CAMERA.shape, bool)
        mask[rows, columns] = True
        reference, exported = (chain(rgb, depth, mask) for chain in (Denoiser(tmp_path / "best.ckpt", 0.5), onnx_chain))
        inside = np.isfinite(reference)
        assert inside.sum() == mask.sum() and np.abs(reference[inside] - depth[inside]).max() > 0.01  # it corrects
        assert np.abs(exported[inside] - reference[inside]).max() < 0.01
    traced = torch.jit.load(str(script))
    for top, left, height, width in ((0, 0, *CAMERA.shape), (10, 20, 30, 40)):
        x = (torch.rand(1, 5, 32, 48),) + ((torch.rand(1, 5, height, width), torch.tensor([top, left, *CAMERA.shape]))
                                           if refine_channels else ())
        np.testing.assert_allclose(traced(*x).detach().numpy(), module.network.eval()(*x).detach().numpy(), atol=1e-4)


def test_an_exported_file_of_another_model_or_version_is_refused_naming_it(tmp_path):
    """A refined model's Denoiser given an export with the coarse model's one input (as an older
    version, without the window, also differs) says which inputs it expected."""
    coarse = export(DenoiseModule(channels=4).network, CAMERA, 0.5, tmp_path / "denoiser.onnx", "onnx")
    refined = save_checkpoint(DenoiseModule(channels=4, residual=True, refine_channels=4), tmp_path / "best.ckpt")
    with pytest.raises(InputError, match="denoiser.onnx: its inputs are input but this model's are input, full, "
                                         "window .* export it again"):
        Denoiser(refined, 0.5, backend="onnx", exported=coarse)


def test_the_exported_model_is_one_file_that_loads_from_anywhere(tmp_path):
    import shutil

    import onnxruntime

    network = DenoiseModule(channels=4).network
    (tmp_path / "models").mkdir()
    written = export(network, CAMERA, 0.5, tmp_path / "models", "onnx")  # a folder: the file inside it
    assert written == tmp_path / "models" / "denoiser.onnx"
    assert [p.name for p in (tmp_path / "models").iterdir()] == ["denoiser.onnx"]  # no data file, no temporary
    (tmp_path / "elsewhere").mkdir()
    moved = Path(shutil.copy(written, tmp_path / "elsewhere" / "copy.onnx"))
    session = onnxruntime.InferenceSession(str(moved), providers=["CPUExecutionProvider"])
    depth = session.run(None, {"input": np.zeros((1, 5, 32, 48), np.float32)})[0]
    assert depth.shape == (1, 1, 32, 48)
    (tmp_path / "a_file").write_text("")  # a path that cannot be written, whoever runs the test
    with pytest.raises(InputError, match="a_file/denoiser.onnx: cannot write the exported model"):
        export(network, CAMERA, 0.5, tmp_path / "a_file" / "denoiser.onnx", "onnx")
