"""Latency of the deployed chain on one LQ frame of 1280x720 (the D435's depth mode) and of
1920x1080 (its color's; no HQ data): the LQ-only mask, the network, and the whole chain (the
LQ-only mask where the model takes one or has a refinement head, which runs on its bounding box
only; the network; the upsampling), for conf/base's model (with its refinement head), the same
without the head (`train.model.refine_channels` 0) and the paper's (untrained: latency does not
depend on the weights), PyTorch and onnxruntime, one and two threads. The head's cost depends on
the objects' box: the frame timed is the one of median box among the rig's first FRAMES, and
the chain with the head on the whole frame (`predict.mask none`) is timed too. Median of REPEATS
runs after one warm-up; the whole chain is timed as `depth-denoise predict` runs it
(`denoise_lq_frame`: with onnxruntime, a refined model's coarse part runs on one thread fewer
while another computes the LQ-only mask)."""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np
import torch

from common import Record, mask_channel, median_ms, parameters, untrained_checkpoint
from depth_denoise.deploy import Denoiser, denoise_lq_frame
from depth_denoise.deploy.export import export, network_size
from depth_denoise.geometry import objects_box
from depth_denoise.masking import LqMaskParams, lq_object_mask
from depth_denoise.model.refine import REACH_PX
from depth_denoise.rig.simulated import SimulatedRig

REPEATS = 10
FRAMES = 12  # the rig's first frames: the one of the median head window is timed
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
    """The LQ-only mask's and each model's figures on one frame of the rig at `size`: of its first
    FRAMES, the one whose refinement head's window is their median share of the frame."""
    rig = SimulatedRig.from_params({**parameters("simulate"), "resolution_scale": size, "num_frames": FRAMES,
                                    "num_unseen_frames": 0}, parameters("rig"))
    camera = rig.lq
    shares = {}
    for index in range(FRAMES):
        pair = rig.render(index)
        left, top, width, height = objects_box(lq_object_mask(pair.lq_rgb, pair.lq_depth, camera, lq_params), REACH_PX)
        shares[index] = 100 * width * height / (camera.width * camera.height)
    index = sorted(shares, key=shares.get)[FRAMES // 2]
    pair = rig.render(index)
    rgb, depth = pair.lq_rgb, pair.lq_depth
    window = f"the refinement head's window (the LQ-only mask's bounding box, {REACH_PX} px wider)"
    record.add(f"{window}, share of a {camera.width}x{camera.height} frame, median of the rig's first {FRAMES} "
               f"(min {min(shares.values()):.1f} %, max {max(shares.values()):.1f} %): frame {index} is timed",
               shares[index], "%")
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
    """The network's (with a refinement head, the head too, on the inputs the chain gives it) and
    the whole chain's milliseconds with PyTorch and onnxruntime, by part; with a head also
    onnxruntime's coarse part alone (which the chain runs while it computes the LQ-only mask) and
    the whole chain with `predict.mask none` (the head on the whole frame)."""
    scale = train["image_scale"]
    with tempfile.TemporaryDirectory() as tmp:
        checkpoint = untrained_checkpoint(train, Path(tmp) / "model.ckpt")
        threshold = train["detail_threshold_mm"]
        torch_chain = Denoiser(checkpoint, scale, detail_threshold_mm=threshold)
        onnx = export(torch_chain.network, camera, scale, Path(tmp) / "denoiser.onnx", "onnx")
        onnx_chain = Denoiser(checkpoint, scale, backend="onnx", exported=onnx, detail_threshold_mm=threshold,
                              threads=threads)
        chains = {"PyTorch": torch_chain, "onnxruntime": onnx_chain}
        figures, calls = {}, {backend: network_calls(chain, rgb, depth, mask) for backend, chain in chains.items()}
        for backend, chain in chains.items():
            with torch.no_grad():
                figures[f"network, {backend}"] = median_ms(lambda c=chain, k=calls[backend]: run_calls(c, k), REPEATS)
        onnx_calls = calls["onnxruntime"]
        if torch_chain.network.refines:
            coarse_threads = onnx_chain._coarse_session.get_session_options().intra_op_num_threads
            figures[f"the network's coarse part alone, onnxruntime on {coarse_threads} thread(s)"] = median_ms(
                lambda: onnx_chain._coarse(*onnx_calls["_coarse"]), REPEATS)
        for backend, chain in chains.items():
            figures[f"whole chain, {backend}"] = median_ms(
                lambda c=chain: denoise_lq_frame(rgb, depth, camera, c, lq_params, "lq"), REPEATS)
        if torch_chain.network.refines:
            figures["whole chain, onnxruntime, predict.mask none (the head on the whole frame)"] = median_ms(
                lambda: denoise_lq_frame(rgb, depth, camera, onnx_chain, lq_params, "none"), REPEATS)
        for name, output in {name: getattr(onnx_chain, name)(*args) for name, args in onnx_calls.items()}.items():
            setattr(onnx_chain, name, lambda *_, held=output: held)  # the chain less its network
        figures["input and upsampling (network output held)"] = median_ms(lambda: onnx_chain(rgb, depth, mask),
                                                                          REPEATS)
    return figures


def network_calls(chain: Denoiser, rgb: np.ndarray, depth: np.ndarray, mask: np.ndarray) -> dict[str, tuple]:
    """The calls of the network that `chain` makes on this frame, in order, with their arguments:
    `Denoiser._forward`, or a refined model's `_coarse` and `_head`."""
    calls: dict[str, tuple] = {}

    def recorded(name: str):
        method = getattr(chain, name)

        def call(*args):
            calls.setdefault(name, args)  # the first call's: a method runs once per frame
            return method(*args)
        return call

    for name in ("_forward", "_coarse", "_head"):
        setattr(chain, name, recorded(name))
    chain(rgb, depth, mask)
    for name in ("_forward", "_coarse", "_head"):
        delattr(chain, name)
    return calls


def run_calls(chain: Denoiser, calls: dict[str, tuple]) -> None:
    """The network's `calls` (`network_calls`) again."""
    for name, args in calls.items():
        getattr(chain, name)(*args)


if __name__ == "__main__":
    main()
