"""The mask stage: every aligned frame's two masks, in worker processes."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from depth_denoise.frames.store import Frame, FrameStore, FrameStream, FrameTasks
from depth_denoise.masking.lq_mask import LqMaskParams, lq_object_mask
from depth_denoise.masking.mask import MaskParams, hq_object_mask, object_mask
from depth_denoise.parallel import Parallel


@dataclass(frozen=True)
class FrameMasker:
    """Masks frame `index` of an aligned frame store (picklable: runs in worker processes)."""

    store: FrameStore
    params: MaskParams
    lq_params: LqMaskParams

    def __call__(self, index: int) -> Frame:
        frame = self.store[index]
        camera = self.store.lq_camera
        hq_mask = hq_object_mask(frame, camera, self.params)
        return replace(frame, mask=object_mask(frame, camera, self.params, hq_mask), hq_mask=hq_mask,
                       lq_mask=lq_object_mask(frame.lq_rgb, frame.lq_depth, camera, self.lq_params))


def mask_store(aligned: FrameStore, params: MaskParams, lq_params: LqMaskParams, parallel: Parallel) -> FrameStream:
    """Every aligned frame with its object mask (from the HQ frame, refined by the LQ one), the HQ
    one it was refined from and its LQ-only mask, in `parallel`'s processes or cluster tasks, each
    writing its own frame (a frame without objects keeps an empty mask: the store flags it in
    `empty_frames`)."""
    masker, indices = FrameMasker(aligned, params, lq_params), list(range(len(aligned)))
    return FrameStream(frame_ids=aligned.frame_ids, lq_camera=aligned.lq_camera, extrinsic=aligned.extrinsic,
                       with_mask=True, with_hq_mask=True, with_lq_mask=True,
                       tasks=FrameTasks(masker, indices, parallel),
                       lq_depth=aligned.lq_depth,
                       made_from={"aligned_store": aligned.store_id, "mask": asdict(params),
                                  "lq_mask": asdict(lq_params)})
