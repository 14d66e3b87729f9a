"""Errors of the planners stage: registry look-ups, plugin loading and unsupported grasp types."""

from __future__ import annotations

from grasp_type_bench.errors import ConfigError, GraspTypeBenchError

__all__ = [
    "DuplicatePlannerError",
    "InvalidPlanError",
    "NoFeasiblePlanError",
    "PlannerInputError",
    "PlannerLoadError",
    "UnknownPlannerError",
    "UnsupportedGraspTypeError",
]


class UnknownPlannerError(ConfigError, KeyError):
    """No planner is registered under the requested name.

    The message lists the available names and a did-you-mean suggestion.
    """

    def __str__(self) -> str:  # KeyError would quote the message; keep it readable.
        return str(self.args[0]) if self.args else ""


class DuplicatePlannerError(GraspTypeBenchError, RuntimeError):
    """Two different targets were registered under one planner name (names both targets)."""


class PlannerLoadError(GraspTypeBenchError, RuntimeError):
    """A registered planner target cannot be imported or does not satisfy the Planner protocol."""


class UnsupportedGraspTypeError(ConfigError):
    """A planner was asked for a grasp type it does not plan (names it and the supported ones)."""


class InvalidPlanError(GraspTypeBenchError, ValueError):
    """A planner produced a malformed plan (wrong shape, non-finite, preshape out of limits)."""


class PlannerInputError(GraspTypeBenchError, ValueError):
    """A planner was not given what it needs to plan (e.g. the oracle without privileged state)."""


class NoFeasiblePlanError(GraspTypeBenchError, RuntimeError):
    """A planner found no candidate its feasibility check accepts (unreachable or colliding).

    The benchmark records the trial as ``no_feasible_plan``, the planner's own outcome.

    Attributes:
        verdicts: Count of each check verdict among the candidates tried.
    """

    def __init__(self, message: str, verdicts: dict[str, int] | None = None) -> None:
        super().__init__(message)
        self.verdicts = dict(verdicts or {})
