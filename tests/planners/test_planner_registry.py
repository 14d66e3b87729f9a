"""The planner registry: one path for decorators and entry points, and its error messages."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Mapping

import numpy as np
import pytest

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners import (
    DuplicatePlannerError,
    GraspPlan,
    HeuristicPlanner,
    PlannerLoadError,
    PlannerRegistry,
    UnknownPlannerError,
    available_planners,
    make_planner,
)


class _Toy:
    """Toy planner used by the registry tests."""

    name = "toy"
    version = "0.1"
    supported_types = (GraspType.POWER,)

    def __init__(self, standoff: float = 0.05) -> None:
        self.standoff = standoff

    def reset(self, seed: int | None = None) -> None:
        pass

    def plan(self, observation: Mapping[str, np.ndarray], grasp_type=None) -> GraspPlan:
        raise NotImplementedError  # never called here


class _Other(_Toy):
    pass


def _fresh() -> PlannerRegistry:
    # No built-in modules and an entry-point group nobody declares: an empty registry.
    return PlannerRegistry(group="grasp_type_bench.tests.none", builtin_modules=())


def test_builtin_heuristic_is_listed_with_its_distribution() -> None:
    infos = {i.name: i for i in available_planners()}
    info = infos["heuristic"]
    assert info.distribution == "grasp-type-bench"
    assert info.target == "grasp_type_bench.planners.heuristic:HeuristicPlanner"
    assert info.version == HeuristicPlanner.version
    assert info.supported_types == (GraspType.PRECISION, GraspType.POWER)
    assert isinstance(make_planner("heuristic", seed=3), HeuristicPlanner)


def test_decorator_registration_and_construction() -> None:
    reg = _fresh()
    reg.register("toy")(_Toy)
    planner = reg.make("toy", standoff=0.02)
    assert isinstance(planner, _Toy) and planner.standoff == 0.02
    (info,) = reg.available()
    assert info.name == "toy" and info.version == "0.1"
    assert info.supported_types == (GraspType.POWER,)
    assert info.summary == "Toy planner used by the registry tests."
    assert info.target.endswith("test_planner_registry:_Toy")


def test_registering_the_same_target_twice_is_harmless() -> None:
    reg = _fresh()
    reg.register("toy")(_Toy)
    reg.register("toy")(_Toy)
    assert reg.names() == ["toy"]


def test_duplicate_names_raise_naming_both_targets() -> None:
    reg = _fresh()
    reg.register("toy")(_Toy)
    with pytest.raises(DuplicatePlannerError) as exc:
        reg.register("toy")(_Other)
    mod, dist = _Toy.__module__, reg._entries["toy"].distribution
    assert str(exc.value) == (
        f"planner name 'toy' is registered twice: {mod}:_Toy (from {dist}) "
        f"and {mod}:_Other (from {dist}); rename one of them"
    )


def test_unknown_name_lists_names_and_suggests() -> None:
    reg = _fresh()
    reg.register("toy")(_Toy)
    reg.register("heuristic-x")(_Other)
    with pytest.raises(UnknownPlannerError) as exc:
        reg.make("toi")
    assert (
        str(exc.value)
        == "unknown planner 'toi'; did you mean 'toy'? available: 'heuristic-x', 'toy'"
    )
    with pytest.raises(UnknownPlannerError) as exc:
        reg.make("zzz")
    assert str(exc.value) == "unknown planner 'zzz'; available: 'heuristic-x', 'toy'"


def test_global_unknown_name_suggests_heuristic() -> None:
    with pytest.raises(UnknownPlannerError, match=r"did you mean 'heuristic'\?"):
        make_planner("heuristc")


def test_kwargs_must_be_json_serialisable() -> None:
    reg = _fresh()
    reg.register("toy")(_Toy)
    with pytest.raises(ConfigError) as exc:
        reg.make("toy", standoff=np.float32(0.1))
    assert str(exc.value).startswith(
        "planner 'toy': keyword argument 'standoff' must be JSON-serialisable"
    )
    with pytest.raises(ConfigError, match="must be JSON-serialisable"):
        reg.make("toy", standoff=float("nan"))


def test_rejected_kwargs_list_the_accepted_ones() -> None:
    reg = _fresh()
    reg.register("toy")(_Toy)
    with pytest.raises(
        ConfigError, match=r"rejects keyword arguments \['stand_off'\].*accepted: standoff"
    ):
        reg.make("toy", stand_off=0.1)


def test_heuristic_unknown_option_lists_valid_ones() -> None:
    with pytest.raises(
        ConfigError, match=r"unknown heuristic planner option\(s\) \['standof'\]; valid: "
    ):
        make_planner("heuristic", standof=0.1)


def test_invalid_names_are_refused() -> None:
    with pytest.raises(ConfigError, match="invalid planner name 'My Planner'"):
        _fresh().register("My Planner")(_Toy)


def test_target_without_version_is_a_load_error() -> None:
    reg = _fresh()

    def factory() -> _Toy:
        return _Toy()

    reg.register("toy")(factory)
    with pytest.raises(PlannerLoadError, match="does not declare version, supported_types"):
        reg.info("toy")


def test_product_must_be_a_planner_with_the_registered_name() -> None:
    reg = _fresh()
    reg.register("not-a-planner")(dict)
    with pytest.raises(PlannerLoadError, match="built a dict that is not a Planner: missing name"):
        reg.make("not-a-planner")
    reg.register("toy2")(_Toy)
    with pytest.raises(PlannerLoadError, match=r"registered as 'toy2' .* reports name 'toy'"):
        reg.make("toy2")


def test_cli_lists_planners() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "grasp_type_bench.cli", "planners"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout
    lines = out.splitlines()
    assert lines[0].split() == ["name", "version", "types", "distribution"]
    assert any(
        line.split()
        == ["heuristic", HeuristicPlanner.version, "precision,power", "grasp-type-bench"]
        for line in lines[2:]
    )
    data = json.loads(
        subprocess.run(
            [sys.executable, "-m", "grasp_type_bench.cli", "planners", "--json"],
            capture_output=True,
            text=True,
            check=True,
            timeout=60,
        ).stdout
    )
    assert {"name": "heuristic", "distribution": "grasp-type-bench"}.items() <= data[0].items()
