"""Parameter sections as frozen dataclasses, built once at the node boundary.

`parse_params(MaskParams, params, "dataset.mask")` refuses an unknown key naming the closest
known one ("did you mean ...?"), names a missing one, parses a field typed as a dataclass from
its sub-section, and turns YAML lists into tuples where a field is typed as a tuple.
"""

from __future__ import annotations

import dataclasses
import difflib
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar, Union

from depth_denoise.errors import InputError

P = TypeVar("P")


def parse_params(cls: type[P], values: Any, section: str) -> P:
    """`cls` (a dataclass) from the mapping `values` of parameter section `section`."""
    if not isinstance(values, Mapping):
        raise InputError(f"parameter {section} must be a mapping of keys, got {values!r}")
    fields = {field.name: field for field in dataclasses.fields(cls) if field.init}
    for key in values:
        if key not in fields:
            raise InputError(f"parameter {section}.{key} is not known{_did_you_mean(key, fields)}")
    missing = [name for name, field in fields.items() if name not in values
               and field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING]
    if missing:
        raise InputError(f"parameter {section}.{missing[0]} is missing"
                         + (f" (and {', '.join(missing[1:])})" if missing[1:] else ""))
    hints = typing.get_type_hints(cls)
    return cls(**{key: _convert(hints[key], value, f"{section}.{key}") for key, value in values.items()})


def check_choice(value: Any, choices: tuple[Any, ...], parameter: str) -> None:
    """Raise naming `parameter` unless `value` is one of `choices`."""
    if value not in choices:
        raise InputError(f"parameter {parameter} must be one of {choices}, got {value!r}")


def check_non_negative(value: Any, parameter: str) -> None:
    """Raise naming `parameter` unless `value` is a number >= 0."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise InputError(f"parameter {parameter} must be a number >= 0, got {value!r}")


def check_positive_or_null(value: Any, parameter: str, null: str = "") -> None:
    """Raise naming `parameter` unless `value` is None or an integer >= 1 (`null` says what None means)."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
        raise InputError(f"parameter {parameter} must be a positive integer or null{null}, got {value!r}")


def _did_you_mean(key: str, known: Mapping[str, Any]) -> str:
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]}?)" if close else f" (known keys: {', '.join(known)})"


def _convert(hint: Any, value: Any, section: str) -> Any:
    """`value` shaped by the type `hint`: dataclasses parsed, lists made tuples, recursively; a
    flag must be true or false (YAML's 1 or "yes" is refused)."""
    if hint is bool and not isinstance(value, bool):
        raise InputError(f"parameter {section} must be true or false, got {value!r}")
    origin = typing.get_origin(hint)
    if origin in (Union, types.UnionType):
        if value is None:
            return None
        shaped = [arg for arg in typing.get_args(hint) if arg is not type(None)]
        return _convert(shaped[0], value, section) if len(shaped) == 1 else value
    if dataclasses.is_dataclass(hint) and isinstance(value, Mapping):
        from_dict = getattr(hint, "from_dict", None)  # a type that checks itself (Camera)
        return from_dict(value, section) if from_dict else parse_params(hint, value, section)
    if origin is tuple and isinstance(value, (list, tuple)):
        args = typing.get_args(hint)
        items = args[:1] * len(value) if len(args) == 2 and args[1] is Ellipsis else args
        if len(items) != len(value):
            raise InputError(f"parameter {section} must have {len(items)} entries, got {list(value)}")
        return tuple(_convert(item, entry, section) for item, entry in zip(items, value, strict=True))
    if origin in (dict, Mapping, typing.get_origin(Mapping[str, Any])) and isinstance(value, Mapping):
        _, item = typing.get_args(hint) or (Any, Any)
        return {key: _convert(item, entry, f"{section}.{key}") for key, entry in value.items()}
    return value
