"""The planner contract check that plugin authors run (``grasp-type-bench check-planner NAME``).

It builds the planner, runs it on real observations of built-in objects (rendered by
``GraspType-v0``, the env imported only here, when the check runs) and checks what the
benchmark relies on: the declared members, a :class:`GraspPlan` of the requested type for every
supported type (a plan of another type is refused by the benchmark), an action the env accepts,
determinism for a seed, and the errors for unsupported and unknown types. Each check is
reported, passed or failed, with the reason; nothing raises for a broken planner.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grasp_type_bench.errors import ConfigError, GraspTypeBenchError
from grasp_type_bench.grasp_types import GraspType

__all__ = ["CHECK_OBJECTS", "ContractCheck", "ContractReport", "check_planner"]

#: Built-in objects (and seeds) whose observations the check plans on.
CHECK_OBJECTS: tuple[tuple[str, int], ...] = (("builtin/mustard_bottle", 0), ("builtin/mug", 1))


@dataclass(frozen=True)
class ContractCheck:
    """One check: its name, whether it passed, and why (or what was seen)."""

    name: str
    passed: bool
    detail: str = ""


@dataclass(frozen=True)
class ContractReport:
    """Every check of one planner.

    Attributes:
        planner: The planner's name (or the name asked for when it could not be built).
        checks: The checks, in the order they ran.
    """

    planner: str
    checks: tuple[ContractCheck, ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        """Whether every check passed."""
        return all(c.passed for c in self.checks)

    def lines(self) -> list[str]:
        """One ``PASS``/``FAIL`` line per check, then a summary."""
        out = [
            f"{'PASS' if c.passed else 'FAIL'}  {c.name}" + (f": {c.detail}" if c.detail else "")
            for c in self.checks
        ]
        failed = sum(not c.passed for c in self.checks)
        out.append(
            f"planner {self.planner!r}: "
            + ("every check passed" if not failed else f"{failed} of {len(self.checks)} failed")
        )
        return out


#: Ground truth of the check's own observations (by ``id`` of the observation dict), handed to
#: privileged planners only, as the benchmark does.
_PRIVILEGED: dict[int, Any] = {}


def _observations(objects: Sequence[tuple[str, int]]) -> list[tuple[str, dict[str, np.ndarray]]]:
    import gymnasium as gym

    env = gym.make("GraspType-v0", object_ids=[o for o, _ in objects], privileged=True)
    out = []
    for oid, seed in objects:
        obs, info = env.reset(seed=seed, options={"object": oid})
        _PRIVILEGED[id(obs)] = info["privileged"]
        out.append((f"{oid} seed {seed}", obs))
    return out  # the env stays open: a privileged planner simulates in its scene


def _call(planner: Any, obs: Mapping[str, np.ndarray], gtype: Any) -> Any:
    """``planner.plan(obs, gtype)``, with the ground truth for a privileged planner."""
    if getattr(planner, "privileged", False) is True:
        if id(obs) not in _PRIVILEGED:
            raise AssertionError(
                "a privileged planner needs the trial's ground truth: check it on the default "
                "observations (rendered with privileged=True)"
            )
        return planner.plan(obs, gtype, privileged=_PRIVILEGED[id(obs)])
    return planner.plan(obs, gtype)


class _Checker:
    def __init__(self) -> None:
        self.checks: list[ContractCheck] = []

    def run(self, name: str, fn: Callable[[], str | None]) -> bool:
        """Run one check; an AssertionError or any exception fails it with its message."""
        try:
            detail = fn() or ""
        except AssertionError as exc:
            self.checks.append(ContractCheck(name, False, str(exc)))
            return False
        except Exception as exc:  # a broken planner is a finding, not a crash of the check
            self.checks.append(ContractCheck(name, False, f"raised {type(exc).__name__}: {exc}"))
            return False
        self.checks.append(ContractCheck(name, True, detail))
        return True


def _members(planner: Any, registered: str | None) -> str:
    from grasp_type_bench.planners.base import Planner
    from grasp_type_bench.planners.registry import NAME_PATTERN

    assert isinstance(planner, Planner), (
        "not a Planner: it needs name, version, supported_types, reset() and plan()"
    )
    assert isinstance(planner.name, str) and NAME_PATTERN.match(planner.name), (
        f"name {planner.name!r} must be a lower-case string of a-z, 0-9, '-', '_', '.'"
    )
    assert registered is None or planner.name == registered, (
        f"name {planner.name!r} differs from the registered name {registered!r}"
    )
    assert isinstance(planner.version, str) and planner.version, (
        f"version must be a non-empty string, got {planner.version!r}"
    )
    types = tuple(planner.supported_types)
    assert types and all(isinstance(t, GraspType) for t in types), (
        f"supported_types must be a non-empty tuple of GraspType, got {planner.supported_types!r}"
    )
    assert len(set(types)) == len(types), f"supported_types repeats a type: {types!r}"
    return f"name {planner.name!r}, version {planner.version!r}, types " + ", ".join(
        t.label for t in types
    )


def _plan_of(planner: Any, obs: Mapping[str, np.ndarray], gtype: GraspType | None) -> Any:
    from grasp_type_bench.envs.actions import parse_action
    from grasp_type_bench.planners.base import GraspPlan

    plan = _call(planner, obs, gtype)
    assert isinstance(plan, GraspPlan), f"plan() returned a {type(plan).__name__}, not a GraspPlan"
    parse_action(plan.to_action())  # the env accepts it (raises InvalidActionError otherwise)
    json.dumps(dict(plan.diagnostics))
    return plan


def _same(a: Any, b: Any) -> bool:
    return (
        a.grasp_type == b.grasp_type
        and np.array_equal(a.palm_pose, b.palm_pose)
        and np.array_equal(a.preshape, b.preshape)
    )


def check_planner(
    planner: str | Any,
    planner_kwargs: Mapping[str, Any] | None = None,
    seed: int = 0,
    observations: Sequence[tuple[str, Mapping[str, np.ndarray]]] | None = None,
) -> ContractReport:
    """Check a planner against the contract the benchmark relies on.

    Args:
        planner: A registered planner name (built with ``make_planner(name, **planner_kwargs)``,
            twice, to compare two instances) or a planner instance.
        planner_kwargs: Keyword arguments when ``planner`` is a name.
        seed: Seed for the determinism checks.
        observations: ``(label, observation)`` pairs to plan on; default: ``GraspType-v0``
            renders of :data:`CHECK_OBJECTS`.

    Returns:
        The report; ``report.ok`` is True when every check passed.
    """
    from grasp_type_bench.planners.errors import UnsupportedGraspTypeError
    from grasp_type_bench.planners.registry import make_planner

    c = _Checker()
    name = planner if isinstance(planner, str) else str(getattr(planner, "name", "?"))
    instances: list[Any] = []
    if isinstance(planner, str):
        kwargs = dict(planner_kwargs or {})

        def build() -> None:
            instances.extend([make_planner(name, **kwargs), make_planner(name, **kwargs)])

        if not c.run("builds with make_planner", build):
            return ContractReport(name, tuple(c.checks))
    else:
        instances = [planner]
    first = instances[0]
    registered = name if isinstance(planner, str) else None
    if not c.run("declares name, version, supported_types", lambda: _members(first, registered)):
        return ContractReport(name, tuple(c.checks))
    obs_list = list(observations) if observations is not None else _observations(CHECK_OBJECTS)
    types = tuple(first.supported_types)
    for label, obs in obs_list:
        for gtype in types:

            def typed(obs: Mapping[str, np.ndarray] = obs, gtype: GraspType = gtype) -> str:
                first.reset(seed)
                plan = _plan_of(first, obs, gtype)
                assert plan.grasp_type == gtype, (
                    f"asked for {gtype.label!r}, returned a {plan.grasp_type.label!r} plan (the "
                    "benchmark refuses it as planning_failed; beware `grasp_type or <default>`: "
                    "GraspType.PRECISION is 0, so it is falsy)"
                )
                return f"palm at {np.round(plan.palm_pose[:3], 3).tolist()} m"

            c.run(f"plan({label}, {gtype.label!r}) is a valid {gtype.label} plan", typed)

        def untyped(obs: Mapping[str, np.ndarray] = obs) -> str:
            first.reset(seed)
            plan = _plan_of(first, obs, None)
            assert plan.grasp_type in types, (
                f"plan() without a type returned {plan.grasp_type.label!r}, not a supported type"
            )
            return f"chose {plan.grasp_type.label!r}"

        c.run(f"plan({label}) without a type returns a supported type", untyped)
    if obs_list:
        label, obs = obs_list[0]

        def deterministic() -> str:
            for gtype in types:
                first.reset(seed)
                a = _call(first, obs, gtype)
                first.reset(seed)
                assert _same(a, _call(first, obs, gtype)), (
                    f"reset({seed}) does not replay the {gtype.label} plan"
                )
                if len(instances) > 1:
                    instances[1].reset(seed)
                    assert _same(a, _call(instances[1], obs, gtype)), (
                        f"two planners reset with seed {seed} plan different {gtype.label} grasps"
                    )
            return f"on {label}"

        c.run(f"deterministic for seed {seed}", deterministic)
        for gtype in (t for t in GraspType if t not in types):

            def unsupported(gtype: GraspType = gtype) -> None:
                try:
                    _call(first, obs, gtype)
                except UnsupportedGraspTypeError as exc:
                    assert gtype.label in str(exc), f"the message does not name the type: {exc}"
                    return
                raise AssertionError(
                    f"planned an unsupported {gtype.label!r} grasp instead of raising "
                    "UnsupportedGraspTypeError (use resolve_grasp_type)"
                )

            c.run(f"refuses the unsupported type {gtype.label!r}", unsupported)

        def unknown() -> None:
            try:
                _call(first, obs, "pinch")
            except ConfigError:
                return
            except GraspTypeBenchError as exc:
                raise AssertionError(f"raised {type(exc).__name__}, expected ConfigError") from exc
            raise AssertionError("accepted the unknown grasp type 'pinch'")

        c.run("refuses an unknown grasp type", unknown)
    return ContractReport(name, tuple(c.checks))
