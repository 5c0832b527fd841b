"""Parameter sections as frozen dataclasses, parsed once at the node boundary.

A section subclasses `Section` and names itself (`SECTION = "dataset.mask"`); its
`from_params(values)` refuses an unknown key naming the closest known one ("did you mean ...?"),
names a missing one, parses a field typed as a dataclass from its sub-section, turns YAML lists
into tuples where a field is typed as a tuple, and enforces the type hints: `int` (an integer,
not a flag), `float` (a finite number), `bool` (true or false), `Literal[...]` (one of the
choices), with the ranges of `number(...)` fields. Values are checked, never converted, so
a parsed section records exactly what the configuration said.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, TypeVar, Union

from depth_denoise.errors import InputError

P = TypeVar("P")
S = TypeVar("S", bound="Section")


class Section:
    """Base of a parameter section: `SECTION` is its dotted name in the configuration."""

    SECTION: ClassVar[str]

    @classmethod
    def from_params(cls: type[S], values: Mapping[str, Any]) -> S:
        """The section from its mapping; raises naming a missing, unknown or bad parameter."""
        return parse_params(cls, values, cls.SECTION)


def number(default: Any = dataclasses.MISSING, *, minimum: float | None = None, above: float | None = None,
           maximum: float | None = None) -> Any:
    """A dataclass field whose number must be >= `minimum`, > `above` and <= `maximum` (None:
    unbounded); `default` as for `dataclasses.field`."""
    return dataclasses.field(default=default, metadata={"minimum": minimum, "above": above, "maximum": maximum})


def parse_params(cls: type[P], values: Any, section: str) -> P:
    """`cls` (a dataclass) from the mapping `values` of parameter section `section`."""
    if not isinstance(values, Mapping):
        raise InputError(f"parameter {section} must be a mapping of keys, got {values!r}")
    fields = {field.name: field for field in dataclasses.fields(cls) if field.init}
    for key in values:
        if key not in fields:
            raise InputError(f"parameter {section}.{key} is not known{did_you_mean(key, fields)}")
    missing = [name for name, field in fields.items() if name not in values
               and field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING]
    if missing:
        raise InputError(f"parameter {section}.{missing[0]} is missing"
                         + (f" (and {', '.join(missing[1:])})" if missing[1:] else ""))
    hints = typing.get_type_hints(cls)
    return cls(**{key: _convert(hints[key], value, f"{section}.{key}", fields[key].metadata)
                  for key, value in values.items()})


def did_you_mean(key: str, known: Mapping[str, Any] | list[str]) -> str:
    """" (did you mean X?)" for the closest of `known`, or the list of them."""
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]}?)" if close else f" (known keys: {', '.join(known)})"


def check_choice(value: Any, choices: tuple[Any, ...], parameter: str) -> None:
    """Raise naming `parameter` unless `value` is one of `choices`."""
    if value not in choices:
        raise InputError(f"parameter {parameter} must be one of {choices}, got {value!r}")


def check_number(value: Any, parameter: str, integer: bool = False, minimum: float | None = None,
                 above: float | None = None, maximum: float | None = None, nullable: bool = False) -> None:
    """Raise naming `parameter` unless `value` is a finite number (an integer if `integer`, never a
    flag) within the bounds, or None where `nullable`."""
    if nullable and value is None:
        return
    ok = not isinstance(value, bool) and isinstance(value, int if integer else (int, float)) and math.isfinite(value) \
        and (minimum is None or value >= minimum) and (above is None or value > above) \
        and (maximum is None or value <= maximum)
    if not ok:
        wanted = " and ".join(f"{sign} {bound:g}" for sign, bound in ((">=", minimum), (">", above), ("<=", maximum))
                              if bound is not None)
        raise InputError(f"parameter {parameter} must be {'an integer' if integer else 'a number'}"
                         f"{' ' + wanted if wanted else ''}{' or null' if nullable else ''}, got {value!r}")


def _convert(hint: Any, value: Any, section: str, limits: Mapping[str, Any], nullable: bool = False) -> Any:
    """`value` checked against the type `hint` (and the field's `limits`) and shaped by it:
    dataclasses parsed, lists made tuples, recursively."""
    origin = typing.get_origin(hint)
    if hint is bool:
        if not isinstance(value, bool):
            raise InputError(f"parameter {section} must be true or false, got {value!r}")
        return value
    if hint in (int, float):
        check_number(value, section, hint is int, limits.get("minimum"), limits.get("above"), limits.get("maximum"),
                     nullable)
        return value
    if origin is Literal:
        check_choice(value, typing.get_args(hint), section)
        return value
    if origin in (Union, types.UnionType):
        if value is None:
            return None
        shaped = [arg for arg in typing.get_args(hint) if arg is not type(None)]
        return _convert(shaped[0], value, section, limits, nullable=True) if len(shaped) == 1 else value
    if dataclasses.is_dataclass(hint) and isinstance(value, Mapping):
        from_dict = getattr(hint, "from_dict", None)  # a type that checks itself (Camera)
        return from_dict(value, section) if from_dict else parse_params(hint, value, section)
    if origin is tuple and isinstance(value, (list, tuple)):
        args = typing.get_args(hint)
        items = args[:1] * len(value) if len(args) == 2 and args[1] is Ellipsis else args
        if len(items) != len(value):
            raise InputError(f"parameter {section} must have {len(items)} entries, got {list(value)}")
        return tuple(_convert(item, entry, section, limits) for item, entry in zip(items, value, strict=True))
    if origin in (dict, Mapping, typing.get_origin(Mapping[str, Any])) and isinstance(value, Mapping):
        _, item = typing.get_args(hint) or (Any, Any)
        return {key: _convert(item, entry, f"{section}.{key}", limits) for key, entry in value.items()}
    return value
