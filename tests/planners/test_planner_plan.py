"""GraspPlan: validation, the env action it gives, and its JSON round trip."""

from __future__ import annotations

import json

import numpy as np
import pytest

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners import GraspPlan, InvalidPlanError
from grasp_type_bench.sim.constants import PRESHAPE_LIMITS

POSE = np.array([0.7, 0.0, 0.7, 1.0, 0.0, 0.0, 0.0])
PRESHAPE = PRESHAPE_LIMITS.mean(axis=1)


def _plan(**overrides) -> GraspPlan:
    fields = {
        "grasp_type": GraspType.POWER,
        "palm_pose": POSE,
        "preshape": PRESHAPE,
        "score": 0.25,
        "planning_time_s": 0.01,
        "diagnostics": {"face": "top"},
    }
    fields.update(overrides)
    return GraspPlan(**fields)


def test_to_action_is_the_env_action() -> None:
    action = _plan().to_action()
    assert set(action) == {"grasp_type", "palm_pose", "preshape"}
    assert action["grasp_type"] == 1 and type(action["grasp_type"]) is int
    assert action["palm_pose"].dtype == np.float64 and action["palm_pose"].shape == (7,)
    assert action["preshape"].dtype == np.float64 and action["preshape"].shape == (8,)
    action["palm_pose"][0] = 9.0  # a fresh copy: the plan is unchanged
    assert _plan().palm_pose[0] == 0.7


def test_fields_are_read_only_and_normalised() -> None:
    plan = _plan(grasp_type="precision", palm_pose=POSE.tolist())
    assert plan.grasp_type is GraspType.PRECISION
    with pytest.raises(ValueError, match="read-only"):
        plan.palm_pose[0] = 1.0
    with pytest.raises(TypeError):
        plan.diagnostics["face"] = "x"  # type: ignore[index]


def test_round_trip_through_json() -> None:
    plan = _plan()
    back = GraspPlan.from_dict(json.loads(json.dumps(plan.to_dict())))
    assert back.grasp_type == plan.grasp_type
    assert np.array_equal(back.palm_pose, plan.palm_pose)
    assert np.array_equal(back.preshape, plan.preshape)
    assert back.score == plan.score and dict(back.diagnostics) == {"face": "top"}


def test_shape_error_names_the_field() -> None:
    with pytest.raises(
        InvalidPlanError, match=r"GraspPlan.palm_pose must have shape \(7,\), got \(6,\)"
    ):
        _plan(palm_pose=np.zeros(6))


def test_non_unit_quaternion_is_rejected() -> None:
    with pytest.raises(InvalidPlanError, match=r"quaternion must be unit .* got \|q\| = 2.0"):
        _plan(palm_pose=np.array([0.7, 0.0, 0.7, 2.0, 0.0, 0.0, 0.0]))


def test_preshape_outside_limits_names_the_joint() -> None:
    bad = PRESHAPE.copy()
    bad[6] = PRESHAPE_LIMITS[6, 1] + 0.1
    with pytest.raises(
        InvalidPlanError, match=r"GraspPlan.preshape\[6\] = .* outside the joint limits"
    ):
        _plan(preshape=bad)


def test_non_finite_values_are_rejected() -> None:
    with pytest.raises(InvalidPlanError, match="must be finite"):
        _plan(preshape=np.full(8, np.nan))
    with pytest.raises(InvalidPlanError, match="score must be finite or None"):
        _plan(score=float("inf"))


def test_diagnostics_must_be_json() -> None:
    with pytest.raises(InvalidPlanError, match="diagnostics must be JSON-serialisable"):
        _plan(diagnostics={"array": np.zeros(3)})
