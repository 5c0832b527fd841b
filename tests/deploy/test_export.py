"""The exported network gives what the PyTorch module gives."""

from pathlib import Path

import numpy as np
import pytest
import torch

from depth_denoise.deploy import Denoiser
from depth_denoise.deploy.export import export
from depth_denoise.geometry import Camera
from depth_denoise.model.module import DenoiseModule
from tests.helpers import save_checkpoint

CAMERA = Camera(width=96, height=64, fx=80.0, fy=80.0, cx=48.0, cy=32.0)


@pytest.mark.parametrize("refine_channels", [0, 4])
def test_onnx_and_torchscript_agree_with_pytorch_within_a_hundredth_of_a_millimetre(tmp_path, refine_channels):
    """The coarse model, and one with a refinement head (two inputs: the network's and the full-size one)."""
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
    mask = np.zeros(CAMERA.shape, bool)
    mask[10:50, 20:80] = True
    reference = Denoiser(tmp_path / "best.ckpt", 0.5)(rgb, depth, mask)
    exported = Denoiser(tmp_path / "best.ckpt", 0.5, backend="onnx", exported=onnx)(rgb, depth, mask)
    inside = np.isfinite(reference)
    assert inside.sum() == mask.sum() and np.abs(reference[inside] - depth[inside]).max() > 0.01  # it corrects
    assert np.abs(exported[inside] - reference[inside]).max() < 0.01
    traced = torch.jit.load(str(script))
    x = (torch.rand(1, 5, 32, 48),) + ((torch.rand(1, 5, *CAMERA.shape),) if refine_channels else ())
    np.testing.assert_allclose(traced(*x).detach().numpy(), module.eval()(*x).detach().numpy(), atol=1e-4)


def test_the_exported_model_is_one_file_that_loads_from_anywhere(tmp_path):
    import shutil

    import onnxruntime
    import pytest

    from depth_denoise.errors import InputError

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
