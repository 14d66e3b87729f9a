"""Build frozen config dataclasses from JSON-friendly values (``gym.make`` kwargs, CLI JSON), and
the canonical JSON form that configs are hashed and stored in."""

from __future__ import annotations

import dataclasses
import json
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from grasp_type_bench.errors import ConfigError

__all__ = ["canonical_json", "coerce_config"]

T = TypeVar("T")


def coerce_config(cls: type[T], value: T | Mapping[str, Any] | None, what: str) -> T:
    """``cls()`` for None, ``value`` itself, or ``cls(**value)`` for a dict of its fields.

    Nested dataclass fields may be given as dicts too. Unknown fields raise a
    :class:`ConfigError` naming ``what``, the bad value and the valid field names.
    """
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if not isinstance(value, Mapping):
        raise ConfigError(f"{what} must be a dict of {cls.__name__} fields, got {value!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(value) - set(fields))
    if unknown:
        raise ConfigError(
            f"bad {what} fields {unknown} in {dict(value)!r}; valid: {sorted(fields)}"
        )
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, item in value.items():
        hint = hints.get(name)
        if isinstance(hint, type) and dataclasses.is_dataclass(hint) and isinstance(item, Mapping):
            item = coerce_config(hint, item, f"{what}.{name}")
        kwargs[name] = item
    return cls(**kwargs)


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys, no whitespace and no NaN: the bytes that get hashed and stored."""
    return json.dumps(
        obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    )
