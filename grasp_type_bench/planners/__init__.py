"""Grasp planners: the plugin contract, the registry and the geometric heuristic.

A planner maps an env observation to a :class:`GraspPlan` (the env's action plus a score, timing
and diagnostics). Planners are looked up by name with :func:`make_planner`; built-ins register with
:func:`register_planner`, third-party packages through the entry-point group
``grasp_type_bench.planners`` (see ``docs/writing_a_planner.md``).
"""

from __future__ import annotations

from grasp_type_bench.planners.base import GraspPlan, Planner, resolve_grasp_type
from grasp_type_bench.planners.errors import (
    DuplicatePlannerError,
    InvalidPlanError,
    PlannerLoadError,
    UnknownPlannerError,
    UnsupportedGraspTypeError,
)

# The heuristic module registers the built-in "heuristic" planner when imported.
from grasp_type_bench.planners.heuristic import HeuristicPlanner
from grasp_type_bench.planners.heuristic_config import HeuristicConfig
from grasp_type_bench.planners.registry import (
    ENTRY_POINT_GROUP,
    PlannerInfo,
    PlannerRegistry,
    available_planners,
    make_planner,
    register_planner,
)

__all__ = [
    "ENTRY_POINT_GROUP",
    "DuplicatePlannerError",
    "GraspPlan",
    "HeuristicConfig",
    "HeuristicPlanner",
    "InvalidPlanError",
    "Planner",
    "PlannerInfo",
    "PlannerLoadError",
    "PlannerRegistry",
    "UnknownPlannerError",
    "UnsupportedGraspTypeError",
    "available_planners",
    "make_planner",
    "register_planner",
    "resolve_grasp_type",
]
