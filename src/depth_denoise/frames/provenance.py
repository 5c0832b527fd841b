"""What each stage's output was made from, so that a consumer can check before it trusts it.

Every frame store records `made_from` (its inputs' ids or hashes and the parameters that shaped
it) and a `store_id` derived from that and its frame ids; `split.json` records the masked store
it split. Ids are content-derived, so the same inputs and parameters give the same bytes.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from depth_denoise.errors import InputError

SPLIT_LISTS = ("train", "val", "test", "test_unseen")


def digest(value: Any) -> str:
    """A short stable hash (16 hex digits) of plain data (JSON-serialisable, keys sorted)."""
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=list).encode()).hexdigest()[:16]


def split_digest(split: dict[str, Any]) -> str:
    """The hash of a split's frame lists (what a model or an augmented store was made from)."""
    return digest({name: split[name] for name in SPLIT_LISTS if name in split})


def check_made_from(actual: str | None, expected: str, what: str, remedy: str) -> None:
    """Raise unless the recorded input id `actual` is `expected`; `what` names the two, `remedy`
    says which stage to rerun."""
    if actual is None:
        raise InputError(f"{what}: no provenance recorded (made by an older version): {remedy}")
    if actual != expected:
        raise InputError(f"{what}: made from {actual}, but the current one is {expected}: {remedy}")
