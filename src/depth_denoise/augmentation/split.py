"""Train / val / test split by source frame, before any augmentation (no leakage)."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.frames.raw import UNSEEN_PREFIX
from depth_denoise.params import Section, number

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class SplitParams(Section):
    """`dataset.split`: the train / val / test fractions of the source frames and the seed, and
    optionally how many of the training frames to keep (`train_frames`: a learning curve's point)."""

    SECTION = "dataset.split"

    fractions: tuple[float, ...]
    seed: int
    train_frames: int | None = number(None, minimum=1)



def split_frame_ids(frame_ids: Sequence[str], fractions: Sequence[float], seed: int,
                    train_frames: int | None = None) -> dict[str, list[str]]:
    """A seeded split of `frame_ids` into train / val / test by `fractions` (summing to 1); val
    and test get round(fraction x N) frames, train the rest, or its first `train_frames` in the
    seeded order (so a smaller count's frames are among a larger one's, and val and test stay
    the same). A split the fractions leave empty
    gets one frame (taken from train) with a warning, so a try on a handful of frames runs;
    fewer than 3 frames is an error. Frames `unseen_<n>` (objects never in another frame) all go
    to a fourth list, `test_unseen`."""
    unseen = sorted(frame_id for frame_id in frame_ids if frame_id.startswith(UNSEEN_PREFIX))
    frame_ids = [frame_id for frame_id in frame_ids if not frame_id.startswith(UNSEEN_PREFIX)]
    if len(fractions) != 3 or any(f < 0 for f in fractions) or not np.isclose(sum(fractions), 1.0):
        raise InputError(f"parameter dataset.split.fractions must be three non-negative numbers (train, val, test) "
                         f"summing to 1, got {list(fractions)}")
    count = len(frame_ids)
    if count < 3:
        raise InputError(f"dataset.split needs 3 frames (one each for train, val, test), got {count} with objects "
                         "found: simulate or capture more frames")
    wanted = [count - round(fractions[1] * count) - round(fractions[2] * count),
              round(fractions[1] * count), round(fractions[2] * count)]
    sizes = list(wanted)
    for index in range(3):
        while sizes[index] < 1:  # one frame from the largest split
            sizes[int(np.argmax(sizes))] -= 1
            sizes[index] += 1
    train, val, test = sizes
    if sizes != wanted:
        logger.warning("parameter dataset.split.fractions %s leaves a split empty for %d frames: using train %d, "
                       "val %d, test %d (set other fractions in conf/local/parameters.yml)", list(fractions), count,
                       *sizes)
    order = np.random.default_rng(seed).permutation(count)
    shuffled = [frame_ids[i] for i in order]
    kept = train if train_frames is None else min(train, train_frames)
    return {"train": sorted(shuffled[:kept]), "val": sorted(shuffled[train:train + val]),
            "test": sorted(shuffled[train + val:]), "test_unseen": unseen}
