"""Grasp types and their integer codes: the single place that maps one to the other.

The paper (Lu & Hermans 2019, Sec. III) uses M = 2 types; the design keeps M open: add a member
here and the action space, controllers and models follow.
"""

from __future__ import annotations

import enum

from grasp_type_bench.errors import ConfigError

__all__ = ["GraspType", "parse_grasp_type"]


class GraspType(enum.IntEnum):
    """Grasp type. The integer value is the env's ``grasp_type`` action code."""

    PRECISION = 0
    POWER = 1

    @property
    def label(self) -> str:
        """Lower-case name used in files, CLI flags and tables (``"precision"``)."""
        return self.name.lower()


def parse_grasp_type(value: object) -> GraspType:
    """Convert ``"precision"``/``"power"``/``0``/``1``/a :class:`GraspType` to a GraspType."""
    if isinstance(value, GraspType):
        return value
    if isinstance(value, str):
        try:
            return GraspType[value.strip().upper()]
        except KeyError:
            pass
    else:
        try:
            return GraspType(int(value))  # type: ignore[call-overload]
        except (TypeError, ValueError):
            pass
    valid = ", ".join(f"{t.label!r} ({t.value})" for t in GraspType)
    raise ConfigError(f"unknown grasp type {value!r}; valid: {valid}")
