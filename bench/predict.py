"""Latency of the deployed chain on one LQ frame of 1280x720 (the D435's depth mode) and of
1920x1080 (its color's; no HQ data): the LQ-only mask, the network, and the whole chain (the
mask where the model takes one, the network, the upsampling), for conf/base's model (with its
refinement head), the same without the head (`train.model.refine_channels` 0) and the paper's
(untrained: latency does not depend on the weights), PyTorch and onnxruntime, one and two
threads. Median of REPEATS runs after one warm-up; the whole chain is timed as
`depth-denoise predict` runs it (`denoise_lq_frame`).
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np
import onnxruntime
import torch

from common import Record, mask_channel, median_ms, parameters, untrained_checkpoint
from depth_denoise.deploy import Denoiser, denoise_lq_frame
from depth_denoise.deploy.export import export, network_size
from depth_denoise.masking import LqMaskParams, lq_object_mask
from depth_denoise.model.inputs import input_channels
from depth_denoise.rig.simulated import SimulatedRig

REPEATS = 10
SIZES = (2 / 3, 1.0)  # of the simulated rig's full 1920x1080 LQ camera: 1280x720 and 1920x1080
warnings.filterwarnings("ignore")


def main() -> None:
    lq_params = LqMaskParams.from_params(parameters("dataset")["lq_mask"])
    base = parameters("train")
    head = base["model"]["refine_channels"]
    trains = {f"conf/base (a {head}-channel refinement head)": base,
              "conf/base without its refinement head": {**base, "model": {**base["model"], "refine_channels": 0}},
              "paper": parameters("train", "paper")}
    record = Record("predict")
    for size in SIZES:
        frame_latency(record, size, trains, lq_params)
    record.save()


def frame_latency(record: Record, size: float, trains: dict[str, dict], lq_params: LqMaskParams) -> None:
    """The LQ-only mask's and each model's figures on one frame of the rig at `size`."""
    rig = SimulatedRig.from_params({**parameters("simulate"), "resolution_scale": size, "num_frames": 1,
                                    "num_unseen_frames": 0}, parameters("rig"))
    pair = rig.render(0)
    rgb, depth, camera = pair.lq_rgb, pair.lq_depth, rig.lq
    frame = f"one {camera.width}x{camera.height} LQ frame, median of {REPEATS}"
    for threads in (1, 2):
        torch.set_num_threads(threads)
        record.add(f"LQ-only mask, {frame}, {threads} thread(s)",
                   median_ms(lambda: lq_object_mask(rgb, depth, camera, lq_params), REPEATS), "ms")
        mask = lq_object_mask(rgb, depth, camera, lq_params)
        for name, train in trains.items():
            height, width = network_size(camera, train["image_scale"])
            no_mask = "" if mask_channel(train) else ", no mask channel"
            model = (f"{name} model ({train['model']['channels']} ch, {width}x{height} input{no_mask}), {frame}, "
                     f"{threads} thread(s)")
            for part, ms in model_latency(train, threads, rgb, depth, mask, camera, lq_params).items():
                record.add(f"{part}, {model}", ms, "ms")


def model_latency(train: dict, threads: int, rgb: np.ndarray, depth: np.ndarray, mask: np.ndarray, camera,
                  lq_params: LqMaskParams) -> dict[str, float]:
    """The network's (with a refinement head, the head too) and the whole chain's milliseconds
    with PyTorch and onnxruntime, by part."""
    model, scale = train["model"], train["image_scale"]
    with tempfile.TemporaryDirectory() as tmp:
        checkpoint = untrained_checkpoint(train, Path(tmp) / "model.ckpt")
        threshold = train["detail_threshold_mm"]
        torch_chain = Denoiser(checkpoint, scale, detail_threshold_mm=threshold)
        onnx = export(torch_chain.network, camera, scale, Path(tmp) / "denoiser.onnx", "onnx")
        onnx_chain = Denoiser(checkpoint, scale, backend="onnx", exported=onnx, detail_threshold_mm=threshold)
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = threads
        onnx_chain._session = onnxruntime.InferenceSession(str(onnx), options, providers=["CPUExecutionProvider"])
        channel = mask_channel(train)
        size = network_size(camera, scale)
        inputs = {"input": torch.zeros(1, input_channels(model["valid_channel"], channel), *size)}
        if model.get("refine_channels"):  # the head's input at the frame's size
            inputs["full"] = torch.zeros(1, input_channels(False, channel), *camera.shape)
        with torch.no_grad():
            network_torch = median_ms(lambda: torch_chain.network(*inputs.values()), REPEATS)
        feeds = {name: x.numpy() for name, x in inputs.items()}
        network_onnx = median_ms(lambda: onnx_chain._session.run(None, feeds), REPEATS)
        chain_torch, chain_onnx = (median_ms(lambda c=chain: denoise_lq_frame(rgb, depth, camera, c, lq_params, "lq"),
                                             REPEATS) for chain in (torch_chain, onnx_chain))
        output = onnx_chain._forward(*inputs.values())
        onnx_chain._forward = lambda *_: output  # the chain less its network: the input and the upsampling
        rest = median_ms(lambda: onnx_chain(rgb, depth, mask), REPEATS)
    return {"network, PyTorch": network_torch, "network, onnxruntime": network_onnx,
            "input and upsampling (network output held)": rest, "whole chain, PyTorch": chain_torch,
            "whole chain, onnxruntime": chain_onnx}


if __name__ == "__main__":
    main()
