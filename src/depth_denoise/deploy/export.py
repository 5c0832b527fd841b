"""The trained network exported for deployment: ONNX (onnxruntime) or TorchScript, at the
network's input size for the camera (`image_scale` of its resolution)."""

from __future__ import annotations

import logging
import os
import shutil
import warnings
from pathlib import Path

import torch
from torch import nn

from depth_denoise.errors import InputError
from depth_denoise.geometry import Camera
from depth_denoise.model.inputs import input_channels
from depth_denoise.model.network import DenoiseNetwork

logger = logging.getLogger(__name__)

FORMATS = {"onnx": "denoiser.onnx", "torchscript": "denoiser.pt"}
#: the exported network's inputs: a refined model's take the window of the frame its full-size part covers
INPUTS = ("input", "full", "window")
#: a refined model's ONNX outputs: its depth, and its coarse terms (`DenoiseNetwork.coarse`), so that
#: onnxruntime can run the part that reads only the network's input alone (`Denoiser`)
OUTPUTS = ("depth", "base", "correction")


def input_names(network: DenoiseNetwork) -> tuple[str, ...]:
    """The names of `network`'s exported inputs (`INPUTS`): one, or three with a refinement head."""
    return INPUTS if network.refines else INPUTS[:1]


def output_names(network: DenoiseNetwork) -> tuple[str, ...]:
    """The names of `network`'s ONNX outputs (`OUTPUTS`): the depth, and a refined model's coarse terms."""
    return OUTPUTS if network.refines else OUTPUTS[:1]


class _WithCoarseTerms(nn.Module):
    """A refined network whose coarse terms are outputs beside its depth (`OUTPUTS`)."""

    def __init__(self, network: DenoiseNetwork) -> None:
        super().__init__()
        self.network = network

    def forward(self, x: torch.Tensor, full: torch.Tensor, window: torch.Tensor) -> tuple[torch.Tensor, ...]:
        coarse = self.network.coarse(x)
        return self.network.refined(x, full, window=window, coarse=coarse), *coarse


def network_size(camera: Camera, image_scale: float) -> tuple[int, int]:
    """(height, width) of the network's input for frames of `camera` (`rescale`'s rounding)."""
    return max(1, round(camera.height * image_scale)), max(1, round(camera.width * image_scale))


def export(network: DenoiseNetwork, camera: Camera, image_scale: float, out: Path, kind: str) -> Path:
    """Write the network's forward (network input (1,C,h,w) → depth (1,1,h,w) mm; a refined
    model's inputs `input`, `full` (1,C',H',W') of a window of the camera's frame and `window`
    (4,) int64 (its top, left, the frame's height, width) → (1,1,H',W'); its ONNX model also
    gives the coarse terms, `OUTPUTS`) as `kind` (onnx or torchscript) to `out` (a folder:
    `FORMATS[kind]` inside it). An ONNX model is one self-contained file below ONNX's 2 GB
    limit, above it with its weights beside it in `<name>.data`. Written in a hidden folder
    first and moved into place (the model last), so a failed export leaves no file; a path that
    cannot be written is one error naming it."""
    if kind not in FORMATS:
        raise InputError(f"--format must be one of {tuple(FORMATS)}, got {kind!r}")
    mask_channel = network.mask_channel
    inputs = (torch.zeros(1, input_channels(network.valid_channel, mask_channel), *network_size(camera, image_scale)),)
    if network.refines:  # the full-size part of any window of the frame (the Denoiser's: the objects' box)
        inputs += (torch.zeros(1, input_channels(False, mask_channel), *camera.shape),
                   torch.tensor([0, 0, *camera.shape]))
    names = list(input_names(network))
    window = {2: torch.export.Dim("height", max=camera.height), 3: torch.export.Dim("width", max=camera.width)}
    dynamic = {"x": None, "full": window, "window": None} if network.refines else None
    out = Path(out) / FORMATS[kind] if Path(out).is_dir() else Path(out)
    staging = out.with_name(f".{out.name}.partial")
    network = network.eval()
    try:
        shutil.rmtree(staging, ignore_errors=True)
        staging.mkdir(parents=True)
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if kind == "onnx":
                module = _WithCoarseTerms(network) if network.refines else network
                program = torch.onnx.export(module, inputs, dynamo=True, input_names=names,
                                            output_names=list(output_names(network)), dynamic_shapes=dynamic,
                                            verbose=False)
                program.save(staging / out.name)  # external data (named after the model) only above 2 GB
            else:
                torch.jit.save(torch.jit.trace(network, inputs), str(staging / out.name))
        for file in sorted(staging.iterdir(), key=lambda path: path.name == out.name):
            os.replace(file, out.parent / file.name)
    except OSError as error:
        raise InputError(f"{out}: cannot write the exported model ({error.strerror or error})") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    logger.info("Exported %s for %dx%d network input to %s", kind, inputs[0].shape[3], inputs[0].shape[2], out)
    return out
