"""The approach: minimum-jerk profile, its contact rule, and the static feasibility check."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.executor import GraspExecutor, TrialConfig
from grasp_type_bench.sim.feasibility import FeasibilityChecker
from grasp_type_bench.sim.motion import path_point, profile
from grasp_type_bench.sim.scripted import (
    SCRIPTED_PRESHAPE,
    calibration_cylinder,
    settled_primitive_scene,
    side_grasp_pose,
    top_grasp_pose,
)


def test_min_jerk_starts_and_ends_at_rest() -> None:
    eps = 1e-4
    assert profile("min_jerk", 0.0) == 0.0 and profile("min_jerk", 1.0) == 1.0
    assert profile("min_jerk", 0.5) == pytest.approx(0.5)
    # velocity ~0 at both ends, maximal (15/8) in the middle
    assert profile("min_jerk", eps) / eps < 1e-6
    assert (1.0 - profile("min_jerk", 1 - eps)) / eps < 1e-6
    mid = (profile("min_jerk", 0.5 + eps) - profile("min_jerk", 0.5 - eps)) / (2 * eps)
    assert mid == pytest.approx(15 / 8, rel=1e-6)
    assert profile("linear", 0.3) == 0.3
    assert path_point(6, 0.0) == (0, 0.0) and path_point(6, 1.0) == (4, 1.0)
    with pytest.raises(ValueError, match="unknown"):
        profile("cubic", 0.5)
    with pytest.raises(ConfigError, match="motion_profile"):
        TrialConfig(motion_profile="cubic")


@pytest.mark.parametrize("arm", [True, False])
def test_the_approach_ends_at_the_planned_pose_without_overshoot(arm: bool) -> None:
    model, data, executor = settled_primitive_scene(calibration_cylinder(), arm=arm)
    # a top grasp above the cylinder, high enough to close on air
    pose, preshape = top_grasp_pose(np.array([0.6, 0.0, C.TABLE_TOP_Z + 0.1]), 0.2, 0.15)
    axis = np.array([0.0, 0.0, -1.0])
    site = model.site(C.PALM_SITE).id
    seen: list[float] = []
    executor.observer = lambda d, phase: (
        seen.append(float((d.site_xpos[site] - pose[:3]) @ axis)) if phase == "approach" else None
    )
    outcome = executor.execute(data, GraspType.POWER, pose, preshape)
    assert outcome.failure_reason == "no_contact"
    assert max(seen) < 0.002  # never more than 2 mm past the grasp pose
    assert abs(seen[-1]) < 0.001


def test_pre_grasp_inside_the_table_is_its_own_failure() -> None:
    _model, data, executor = settled_primitive_scene(calibration_cylinder())
    pose, preshape = side_grasp_pose(np.array([0.55, 0.15, C.TABLE_TOP_Z + 0.045]), 0.035, 0.01)
    outcome = executor.execute(data, GraspType.POWER, pose, preshape)
    assert outcome.failure_reason == "pregrasp_collision"
    assert "table" in outcome.detail["contact"]


def _graze(grazing: float) -> str:
    model, data, _ex = settled_primitive_scene(calibration_cylinder())
    config = dataclasses.replace(TrialConfig(), grazing_distance=grazing)
    executor = GraspExecutor(model, arm=True, config=config)
    # the palm ends 5 mm inside the cylinder's surface: the hand touches it in the last cm
    centre = data.body(C.OBJECT_BODY).xpos.copy()
    pose, _preshape = side_grasp_pose(centre, 0.035, -0.005)
    return executor.execute(data, GraspType.POWER, pose, SCRIPTED_PRESHAPE).failure_reason


def test_grazing_contact_in_the_last_centimetres_is_allowed() -> None:
    assert _graze(0.02) != "approach_collision"
    assert _graze(0.0) == "approach_collision"


def test_feasibility_refuses_table_reach_and_clearance_and_accepts_a_good_plan() -> None:
    model, data, executor = settled_primitive_scene(calibration_cylinder())
    checker = FeasibilityChecker(executor, object_clearance=0.0, table_clearance=0.005)
    centre = data.body(C.OBJECT_BODY).xpos.copy()
    good, preshape = side_grasp_pose(centre, 0.035, 0.01)
    assert checker.check(data, good, preshape).ok
    inside_table, _ = side_grasp_pose(np.array([0.55, 0.15, C.TABLE_TOP_Z + 0.045]), 0.035, 0.01)
    assert checker.check(data, inside_table, preshape).reason == "pregrasp_collision"
    far, _ = side_grasp_pose(np.array([1.6, 0.0, 1.0]), 0.035, 0.01)
    assert checker.check(data, far, preshape).reason == "unreachable"
    # the opposed straight thumb reaches ~12 cm out of the palm: 6 cm above the top, it is in
    # the cylinder
    top, _ = top_grasp_pose(centre, 0.2, 0.06)
    verdict = checker.check(data, top, np.array([0, 0, 0, 0, 0, 0, 1.396, 0.6]))
    assert verdict.reason in ("approach_collision", "grasp_clearance")
    assert "thumb" in verdict.detail or verdict.object_clearance < 0
    before = data.qpos.copy()
    checker.check(data, good, preshape)
    np.testing.assert_array_equal(before, data.qpos)  # the start state is not touched
    assert mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION) > 0
