"""The trained network at the camera's resolution: one LQ frame in, denoised depth out."""

from __future__ import annotations

import os
from concurrent.futures import Future
from pathlib import Path
from typing import Any, Literal, get_args

import cv2
import numpy as np
import torch
from scipy import ndimage

from depth_denoise.deploy.export import INPUTS, OUTPUTS, input_names, output_names
from depth_denoise.errors import InputError
from depth_denoise.geometry import box_mask, objects_box, rescale
from depth_denoise.model.inputs import network_input
from depth_denoise.model.network import DenoiseNetwork, load_network
from depth_denoise.model.refine import REACH_PX
from depth_denoise.params import check_choice, check_number

Ablation = Literal["fine_band_only", "network_no_band", "no_refinement"]
ABLATIONS = get_args(Ablation)
#: what each ablation of a refined model keeps of `model.network.REFINED_PARTS` (the head is always left out)
REFINED_ABLATIONS = {"fine_band_only": ("band",), "network_no_band": ("correction",),
                     "no_refinement": ("correction", "band")}
RESIDUAL_ABLATIONS = ("fine_band_only", "network_no_band")  # those of a residual model without a head


class Denoiser:
    """A trained `DenoiseNetwork` applied to one frame at a time: the images are scaled by
    `image_scale` (as in training) and the network's depth interpolated back to the frame's size.
    A residual model adds the LQ depth's fine band (the LQ depth less its image at the network's
    scale, interpolated: what that scale cannot see) shrunk towards 0 by `detail_threshold_mm`
    (soft thresholding, as in wavelet shrinkage: a small fine detail is the D435's noise, a large
    one an edge); 0 keeps all of it. An absolute model's depth is interpolated alone. A model with
    a refinement head does all of this itself, at the frame's size (`DenoiseNetwork.refined`,
    its own threshold), and learns what the threshold misses."""

    def __init__(self, checkpoint: Path, image_scale: float, backend: str = "torch",
                 exported: Path | None = None, detail_threshold_mm: float = 0.0, threads: int | None = None) -> None:
        """`backend` torch runs the checkpoint's network; onnx runs `exported` (the same network
        exported by `depth-denoise export --format onnx`) with onnxruntime, on `threads` threads
        (None: onnxruntime's default, one per core)."""
        self.network, self.hyperparameters = load_network(checkpoint)
        self.image_scale = image_scale
        check_number(detail_threshold_mm, "train.detail_threshold_mm", minimum=0)
        self.detail_threshold_mm = float(detail_threshold_mm)
        check_choice(backend, ("torch", "onnx"), "backend")
        self.backend = backend
        self._session = self._coarse_session = None  # onnxruntime's (`_sessions`)
        if backend == "onnx":
            self._session, self._coarse_session = _sessions(exported, self.network, threads)

    def _forward(self, x: torch.Tensor) -> np.ndarray:
        """A model's without a refinement head: its depth (h,w) mm for input (1,C,h,w), by the
        chosen backend."""
        if self._session is None:
            return self.network(x)[0, 0].float().cpu().numpy()
        return self._session.run(None, {"input": x.numpy()})[0][0, 0]

    def _coarse(self, x: torch.Tensor) -> tuple[Any, Any]:
        """A refined model's coarse terms (`DenoiseNetwork.coarse`) of input (1,C,h,w): tensors,
        or onnxruntime's arrays."""
        if self._coarse_session is None:
            return self.network.coarse(x)
        return tuple(self._coarse_session.run(None, {"input": x.numpy()}))

    def _head(self, x: torch.Tensor, coarse: tuple[Any, Any], full: torch.Tensor, window: torch.Tensor) -> np.ndarray:
        """A refined model's depth (H',W') mm on the `window` of the frame that `full` (1,C',H',W')
        covers, from its `coarse` terms of input `x`, by the chosen backend."""
        if self._session is None:
            return self.network.refined(x, full, window=window, coarse=coarse)[0, 0].float().cpu().numpy()
        feeds = dict(zip((*INPUTS, *OUTPUTS[1:]), (x, full, window, *coarse), strict=True))
        return self._session.run(None, {name: np.asarray(value) for name, value in feeds.items()})[0][0, 0]

    @classmethod
    def from_summary(cls, summary: dict[str, Any], models_dir: Path) -> Denoiser:
        """The denoiser of a training run's summary (data/06_models/model.json): its checkpoint,
        which must be a file of `models_dir`, at its image scale."""
        source = Path(models_dir) / "model.json"
        if "image_scale" not in summary:
            raise InputError(f"{source}: no image_scale (written by an older version): train again")
        checkpoint = (Path(models_dir) / str(summary.get("checkpoint", ""))).resolve()
        if checkpoint.parent != Path(models_dir).resolve():
            raise InputError(f"{source}: checkpoint {summary.get('checkpoint')!r} is not a file of {models_dir}")
        denoiser = cls(checkpoint, summary["image_scale"], detail_threshold_mm=summary.get("detail_threshold_mm", 0.0))
        trained = summary.get("hyperparameters", {})  # what the training run recorded (absent in older ones)
        differ = sorted(key for key, value in trained.items() if denoiser.hyperparameters.get(key) != value)
        if differ:
            key = differ[0]
            raise InputError(f"{checkpoint}: {key} is {denoiser.hyperparameters.get(key)!r} but {source} says "
                             f"{trained[key]!r}: the checkpoint is not the one that training wrote (train again, "
                             "or give the model.json of this checkpoint)")
        return denoiser

    @property
    def ablations(self) -> tuple[str, ...]:
        """The `ABLATIONS` this model has parts for: all three for a refined model, the first two
        for a residual one, none otherwise."""
        if self.network.refines:
            return tuple(REFINED_ABLATIONS)
        return RESIDUAL_ABLATIONS if self.network.residual else ()

    @property
    def needs_mask(self) -> bool:
        """Whether the model was trained with a mask channel (train.input_mask hq or lq)."""
        return self.network.mask_channel

    @property
    def uses_mask(self) -> bool:
        """Whether the mask changes what it gives: a model with a mask channel, or a refinement
        head (which runs on the mask's box only)."""
        return self.needs_mask or self.network.refines

    @torch.no_grad()
    def __call__(self, lq_rgb: np.ndarray, lq_depth: np.ndarray, mask: np.ndarray | Future | None = None,
                 ablation: Ablation | None = None) -> np.ndarray:
        """(H,W,3) uint8 RGB, (H,W) depth mm (NaN missing), (H,W) bool objects → (H,W) float32
        denoised depth in mm inside the mask (holes filled), NaN outside; a model without a mask
        channel denoises the whole frame (`mask` is ignored), or with a refinement head the
        mask's bounding box (the whole frame without a mask). `mask` may be a `Future` of it (the
        mask being computed on another thread): onnxruntime runs a refined model's coarse part
        without a mask channel before waiting for it, on one thread fewer (PyTorch's threads,
        which spin after their work, would compete with the mask's). A residual model's `ablation`
        takes a part away: `fine_band_only` the network's correction (its output is the LQ depth
        at its scale), `network_no_band` the fine band; a refined model's ablations also take its
        head away, and `no_refinement` only the head (the fixed chain with this coarse network)."""
        if ablation is not None:
            check_choice(ablation, ABLATIONS, "ablation")
            if ablation not in self.ablations:
                needs = "a refinement head (train.model.refine_channels above 0)" if ablation == "no_refinement" \
                    else "a residual model (train.model.residual true)"
                raise InputError(f"ablation {ablation} needs {needs}")
        if lq_rgb is None or lq_rgb.shape != (*lq_depth.shape, 3):
            given = "none" if lq_rgb is None else "x".join(map(str, lq_rgb.shape))
            raise InputError(f"the frame's color image is {given}: this model reads RGB (H,W,3) of the depth's "
                             f"{lq_depth.shape[1]}x{lq_depth.shape[0]} size" + (", at that size in its refinement head"
                                                                                 if self.network.refines else ""))
        network, scale = self.network, self.image_scale
        if isinstance(mask, Future) and (self.needs_mask or self.backend == "torch"):
            mask = mask.result()
        if mask is None and self.needs_mask:
            raise InputError("this model was trained with a mask channel (train.input_mask hq or lq): give it a mask")
        if mask is None or not self.uses_mask:
            mask = np.ones(lq_depth.shape, dtype=bool)
        small_mask = rescale(mask, scale) if self.needs_mask else None  # the network's mask channel
        rgb, depth = rescale(lq_rgb, scale), rescale(lq_depth, scale)
        x = torch.from_numpy(network_input(rgb, depth, small_mask, network.depth_scale_mm, network.valid_channel))[None]
        device = next(network.parameters()).device
        x = x.to(device)
        if network.refines:
            return self._refined(x, lq_rgb, lq_depth, mask, ablation)
        if ablation == "fine_band_only":
            depth = network.residual_base(x)[0, 0].float().cpu().numpy() * network.depth_scale_mm
        else:
            depth = self._forward(x)
        # each pixel outside the mask takes its nearest inside value before interpolating, so the
        # objects' border never mixes with background
        nearest = tuple(ndimage.distance_transform_edt(~small_mask, return_distances=False, return_indices=True)) \
            if small_mask is not None and small_mask.any() and not small_mask.all() else slice(None)
        size = lq_depth.shape[::-1]
        full = _upsample(depth[nearest], size)
        if network.residual and ablation != "network_no_band":
            base = network.residual_base(x)[0, 0].float().cpu().numpy() * network.depth_scale_mm
            detail = _shrink(lq_depth - _upsample(base[nearest], size), self.detail_threshold_mm)
            full = np.where(np.isfinite(lq_depth), full + detail, full)
        return np.where(mask, full, np.nan).astype(np.float32)

    def _refined(self, x: torch.Tensor, lq_rgb: np.ndarray, lq_depth: np.ndarray, mask: np.ndarray | Future,
                 ablation: Ablation | None) -> np.ndarray:
        """A refined model's (H,W) float32 depth mm inside `mask` (a model without a mask channel:
        inside its bounding box), NaN elsewhere, for the network's input `x`. Its full-size part
        runs on that region's bounding box `REACH_PX` wider only: there the terms, and the head's
        output in the region, are the whole frame's (`DenoiseNetwork.refined_terms`). Its coarse
        part runs first, then it waits for a `Future` mask (`__call__`)."""
        coarse = self._coarse(x) if ablation is None else None
        mask = mask.result() if isinstance(mask, Future) else mask
        depth = np.full(lq_depth.shape, np.nan, np.float32)
        if not mask.any():
            return depth
        left, top, width, height = objects_box(mask, REACH_PX)
        box = (slice(top, top + height), slice(left, left + width))
        region = mask[box] if self.needs_mask else box_mask(mask[box])  # the crop holds the whole mask
        network, device = self.network, x.device
        full = network_input(lq_rgb[box], lq_depth[box], region if self.needs_mask else None,
                             network.depth_scale_mm, False)
        full = torch.from_numpy(full)[None].to(device)
        window = torch.tensor([top, left, *lq_depth.shape], device=device)
        if ablation is None:
            inside = self._head(x, coarse, full, window)
        else:
            inside = network.refined(x, full, REFINED_ABLATIONS[ablation], window)[0, 0].float().cpu().numpy()
        depth[box] = np.where(region, inside, np.nan)
        return depth


def _sessions(exported: Path | None, network: DenoiseNetwork, threads: int | None) -> tuple[Any, Any]:
    """onnxruntime's sessions of the ONNX model `exported` (`depth-denoise export --format onnx`)
    of `network`, on `threads` threads (None: one per core): the whole network's, or a refined
    model's rest and its coarse part (`DenoiseNetwork.coarse`, cut from the same file), which
    runs on one thread fewer where it does not read the mask (the chain computes the mask
    meanwhile); its names checked against `network`'s."""
    import onnx
    import onnxruntime
    from onnx.utils import Extractor

    if exported is None or not Path(exported).is_file():
        raise InputError(f"{exported}: no exported model: `depth-denoise export --format onnx` writes it")
    model = onnx.load(str(exported), load_external_data=network.refines)  # a refined model's is cut in two
    for kind, given, expected in (("inputs", model.graph.input, input_names(network)),
                                  ("outputs", model.graph.output, output_names(network))):
        if tuple(x.name for x in given) != expected:
            raise InputError(f"{exported}: its {kind} are {', '.join(x.name for x in given)} but this model's are "
                             f"{', '.join(expected)} (exported by an older version, or of another model): export it "
                             "again with `depth-denoise export --format onnx`")

    def session(part: str | bytes, count: int | None) -> Any:
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = count or 0
        # the chain runs the LQ-only mask and the rest between two networks: threads that spin
        # for work after a run take those cores (conf/base's 1280x720 chain, run for run on
        # this project's 2-core machine: 66-102 ms without spinning, 72-112 with it)
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        return onnxruntime.InferenceSession(part, options, providers=["CPUExecutionProvider"])

    if not network.refines:
        return session(str(exported), threads), None
    parts = Extractor(model)
    cores = threads or os.cpu_count() or 1
    coarse = parts.extract_model([INPUTS[0]], list(OUTPUTS[1:]))
    rest = parts.extract_model([*INPUTS, *OUTPUTS[1:]], [OUTPUTS[0]])
    return (session(rest.SerializeToString(), threads),
            session(coarse.SerializeToString(), cores if network.mask_channel else max(1, cores - 1)))


def _upsample(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(h,w) → (H,W) = size[::-1], bilinear."""
    return cv2.resize(image.astype(np.float32), size, interpolation=cv2.INTER_LINEAR)


def _shrink(values: np.ndarray, threshold: float) -> np.ndarray:
    """Soft thresholding: each value moved `threshold` towards 0, and 0 within it (NaN stays)."""
    return np.copysign(np.maximum(np.abs(values) - np.float32(threshold), 0), values)
