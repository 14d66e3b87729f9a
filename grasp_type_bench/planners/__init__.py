"""Grasp planners: the plugin contract, the registry and the geometric heuristic.

A planner maps an env observation to a :class:`GraspPlan` (the env's action plus a score, timing
and diagnostics). Planners are looked up by name with :func:`make_planner`; built-ins register with
:func:`register_planner`, third-party packages through the entry-point group
``grasp_type_bench.planners`` (see ``docs/writing_a_planner.md``).

Names are re-exported lazily, so ``import grasp_type_bench.planners`` (the CLI) does not load
the heuristic (scipy, the perception stage) until a planner is needed; the registry imports
the built-in planner modules on its first look-up, which registers them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from grasp_type_bench._lazy import lazy_exports

if TYPE_CHECKING:
    from grasp_type_bench.planners.base import GraspPlan, Planner, resolve_grasp_type
    from grasp_type_bench.planners.contract import ContractCheck, ContractReport, check_planner
    from grasp_type_bench.planners.errors import (
        DuplicatePlannerError,
        InvalidPlanError,
        PlannerLoadError,
        UnknownPlannerError,
        UnsupportedGraspTypeError,
    )
    from grasp_type_bench.planners.heuristic import HeuristicPlanner
    from grasp_type_bench.planners.heuristic_config import HeuristicConfig
    from grasp_type_bench.planners.registry import (
        ENTRY_POINT_GROUP,
        PlannerInfo,
        PlannerRegistry,
        available_planners,
        check_planner_kwargs,
        make_planner,
        register_planner,
    )

_EXPORTS: dict[str, str] = {
    "GraspPlan": "base",
    "Planner": "base",
    "resolve_grasp_type": "base",
    "ContractCheck": "contract",
    "ContractReport": "contract",
    "check_planner": "contract",
    "DuplicatePlannerError": "errors",
    "InvalidPlanError": "errors",
    "PlannerLoadError": "errors",
    "UnknownPlannerError": "errors",
    "UnsupportedGraspTypeError": "errors",
    "HeuristicPlanner": "heuristic",
    "HeuristicConfig": "heuristic_config",
    "ENTRY_POINT_GROUP": "registry",
    "PlannerInfo": "registry",
    "PlannerRegistry": "registry",
    "available_planners": "registry",
    "check_planner_kwargs": "registry",
    "make_planner": "registry",
    "register_planner": "registry",
}

__all__ = [
    "ENTRY_POINT_GROUP",
    "ContractCheck",
    "ContractReport",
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
    "check_planner",
    "check_planner_kwargs",
    "make_planner",
    "register_planner",
    "resolve_grasp_type",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
