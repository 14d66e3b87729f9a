"""The planner contract, checked on EVERY registered planner (later planners are covered too).

Each planner is built with its default keyword arguments (a registered planner must be
constructible that way) and run on a depth observation of a box on the table, rendered by exact
ray casting with the scene's camera (conftest.py); the env-based checks are in
test_planner_heuristic_sim.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from grasp_type_bench.errors import AssetNotFoundError, ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners import (
    GraspPlan,
    HeuristicPlanner,
    UnsupportedGraspTypeError,
    available_planners,
    make_planner,
)
from grasp_type_bench.sim.constants import PRESHAPE_LIMITS

INFOS = available_planners()


#: Planners that plan from the observation alone (privileged ones, which also need the trial's
#: ground truth, are checked in test_oracle.py and by check_planner on rendered observations).
def _privileged(name: str) -> bool:
    try:
        return getattr(make_planner(name), "privileged", False) is True
    except AssetNotFoundError:
        return False  # not constructible with its defaults: build() skips its checks


NAMES = [info.name for info in INFOS if not _privileged(info.name)]


def build(name: str):
    """``make_planner(name)`` with defaults; skips when the planner's default asset is missing.

    A learned planner loads a trained model shipped in ``assets/``; until one is shipped its
    construction raises AssetNotFoundError and its contract checks cannot run.
    """
    try:
        return make_planner(name)
    except AssetNotFoundError as exc:
        pytest.skip(f"planner {name!r} cannot be built with its defaults: {exc}")


def check_action(action: dict, grasp_type: GraspType) -> None:
    """Assert that ``action`` is a valid GraspType-v0 action of the given type."""
    assert set(action) == {"grasp_type", "palm_pose", "preshape"}
    assert action["grasp_type"] == int(grasp_type)
    pose, preshape = action["palm_pose"], action["preshape"]
    assert pose.shape == (7,) and pose.dtype == np.float64
    assert preshape.shape == (8,) and preshape.dtype == np.float64
    assert np.all(np.isfinite(pose)) and np.all(np.isfinite(preshape))
    assert abs(np.linalg.norm(pose[3:]) - 1.0) < 1e-6
    assert np.all(preshape >= PRESHAPE_LIMITS[:, 0]) and np.all(preshape <= PRESHAPE_LIMITS[:, 1])


def test_at_least_the_builtin_is_registered() -> None:
    assert "heuristic" in NAMES


@pytest.mark.parametrize("name", NAMES)
def test_info_matches_the_constructed_planner(name: str) -> None:
    info = next(i for i in INFOS if i.name == name)
    planner = build(name)
    assert planner.name == info.name
    assert planner.version == info.version
    assert tuple(planner.supported_types) == info.supported_types
    assert info.supported_types, "a planner must support at least one grasp type"


@pytest.mark.parametrize("name", NAMES)
def test_plan_is_a_valid_env_action_for_every_supported_type(
    name: str, standard_observation
) -> None:
    planner = build(name)
    planner.reset(0)
    for gtype in planner.supported_types:
        plan = planner.plan(standard_observation, gtype)
        assert isinstance(plan, GraspPlan)
        assert plan.grasp_type == gtype
        assert plan.planning_time_s > 0.0
        check_action(plan.to_action(), gtype)
    default = planner.plan(standard_observation)
    assert default.grasp_type in planner.supported_types


@pytest.mark.parametrize("name", NAMES)
def test_plans_are_deterministic_for_a_fixed_seed(name: str, standard_observation) -> None:
    a, b = build(name), build(name)
    for gtype in a.supported_types:
        # Two planners with the same seed give the same plan ...
        a.reset(123)
        b.reset(123)
        pa, pb = a.plan(standard_observation, gtype), b.plan(standard_observation, gtype)
        assert np.array_equal(pa.palm_pose, pb.palm_pose)
        assert np.array_equal(pa.preshape, pb.preshape)
        # ... and resetting one planner replays its plans.
        a.reset(123)
        again = a.plan(standard_observation, gtype)
        assert np.array_equal(again.palm_pose, pa.palm_pose)
        assert np.array_equal(again.preshape, pa.preshape)


@pytest.mark.parametrize("name", NAMES)
def test_unsupported_and_invalid_types_raise(name: str, standard_observation) -> None:
    planner = build(name)
    for gtype in GraspType:
        if gtype not in planner.supported_types:
            with pytest.raises(UnsupportedGraspTypeError, match=f"'{gtype.label}'"):
                planner.plan(standard_observation, gtype)
    with pytest.raises(ConfigError, match="unknown grasp type 'pinch'"):
        planner.plan(standard_observation, "pinch")  # type: ignore[arg-type]


def test_unsupported_type_message_names_the_supported_ones(standard_observation) -> None:
    class PrecisionOnly(HeuristicPlanner):
        supported_types = (GraspType.PRECISION,)

    with pytest.raises(UnsupportedGraspTypeError) as exc:
        PrecisionOnly().plan(standard_observation, GraspType.POWER)
    assert str(exc.value) == (
        "planner 'heuristic' does not support grasp type 'power'; supported: 'precision'"
    )
