"""Train / val / test split by source frame, before any augmentation (no leakage)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.frames.raw import UNSEEN_PREFIX
from depth_denoise.params import parse_params


@dataclass(frozen=True)
class SplitParams:
    """`dataset.split`: the train / val / test fractions of the source frames and the seed."""

    fractions: tuple[float, ...]
    seed: int

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> SplitParams:
        """From `dataset.split`; raises naming a missing or unknown parameter."""
        return parse_params(cls, params, "dataset.split")


def split_frame_ids(frame_ids: Sequence[str], fractions: Sequence[float], seed: int) -> dict[str, list[str]]:
    """A seeded split of `frame_ids` into train / val / test by `fractions` (summing to 1); val
    and test get round(fraction x N) frames, train the rest; each must get at least one. Frames
    `unseen_<n>` (objects never in another frame) all go to a fourth list, `test_unseen`."""
    unseen = sorted(frame_id for frame_id in frame_ids if frame_id.startswith(UNSEEN_PREFIX))
    frame_ids = [frame_id for frame_id in frame_ids if not frame_id.startswith(UNSEEN_PREFIX)]
    if len(fractions) != 3 or any(f < 0 for f in fractions) or not np.isclose(sum(fractions), 1.0):
        raise InputError(f"parameter dataset.split.fractions must be three non-negative numbers (train, val, test) "
                         f"summing to 1, got {list(fractions)}")
    count = len(frame_ids)
    val, test = round(fractions[1] * count), round(fractions[2] * count)
    train = count - val - test
    if min(train, val, test) < 1:
        raise InputError(f"parameter dataset.split.fractions {list(fractions)} leaves a split empty for {count} "
                         f"frames (train {train}, val {val}, test {test}): simulate or capture more frames")
    order = np.random.default_rng(seed).permutation(count)
    shuffled = [frame_ids[i] for i in order]
    return {"train": sorted(shuffled[:train]), "val": sorted(shuffled[train:train + val]),
            "test": sorted(shuffled[train + val:]), "test_unseen": unseen}
