"""What each stage's output was made from, so that a consumer can check before it trusts it.

Every frame store records `made_from` (its inputs' ids or hashes and the parameters that shaped
it) and a `store_id` derived from that and its frame ids; `split.json` records the masked store
it split. Ids are content-derived, so the same inputs and parameters give the same bytes.
"""

from __future__ import annotations

import hashlib
import json
from typing import TYPE_CHECKING, Any

from depth_denoise.errors import StageInputError

if TYPE_CHECKING:
    from depth_denoise.frames.store import FrameStore

SPLIT_LISTS = ("train", "val", "test", "test_unseen")


def digest(value: Any) -> str:
    """A short stable hash (16 hex digits) of plain data (JSON-serialisable, keys sorted)."""
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=list).encode()).hexdigest()[:16]


def split_digest(split: dict[str, Any]) -> str:
    """The hash of a split's frame lists (what a model or an augmented store was made from)."""
    return digest({name: split[name] for name in SPLIT_LISTS if name in split})


def check_made_from(actual: str | None, expected: str, what: str, stage: str) -> None:
    """Raise unless the recorded input id `actual` is `expected`; `what` names the two, `stage`
    is the stage that remakes the input."""
    if actual is None:
        raise StageInputError(f"{what}: no provenance recorded (made by an older version)", stage)
    if actual != expected:
        raise StageInputError(f"{what}: made from {actual}, but the current one is {expected}", stage)


def check_split_of(split: dict[str, Any], masked: FrameStore) -> None:
    """Raise unless `split` was made from the masked store `masked`, its lists share no frame,
    and every frame it names is one of the store's."""
    check_made_from(split.get("masked_store"), masked.store_id, f"the split against {masked.path}", "split")
    lists = {name: split.get(name, []) for name in SPLIT_LISTS}
    for index, (name, ids) in enumerate(lists.items()):
        for other in list(lists)[index + 1:]:
            shared = sorted(set(ids) & set(lists[other]))
            if shared:
                raise StageInputError(f"the split names frame(s) {', '.join(shared[:5])} in both {name} and {other} "
                                      "(edited by hand?)", "split")
    unknown = sorted({frame_id for ids in lists.values() for frame_id in ids} - set(masked.frame_ids))
    if unknown:
        raise StageInputError(f"the split names frame(s) {', '.join(unknown[:5])} that {masked.path} does not "
                              "hold (edited by hand?)", "split")


def check_made_from_split(made_from: dict[str, Any], split: dict[str, Any], what: str, stage: str) -> None:
    """Raise unless `made_from` (a store's or a model's record) names `split`; `what` names it."""
    check_made_from(made_from.get("split"), split_digest(split), f"{what} against the split", stage)
