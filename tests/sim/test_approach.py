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
    palm_quat,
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


# ------------------------------------------------- the approach rule on constructed placements
class Placements:
    """Static placements of the floating hand (no physics) in the settled cylinder scene."""

    def __init__(self) -> None:
        self.model, self.data, self.executor = settled_primitive_scene(
            calibration_cylinder(), arm=False
        )

    def place(self, palm_pose: np.ndarray, preshape: np.ndarray) -> mujoco.MjData:
        data = mujoco.MjData(self.model)
        mujoco.mj_copyData(data, self.model, self.data)
        target = self.executor.driver.plan([palm_pose])[0]
        self.executor.place(data, target, self.executor.hand_targets(preshape), static=True)
        return data

    def palm_down(self, height: float) -> mujoco.MjData:
        """Palm facing the table beside the cylinder, its site ``height`` [m] above the top:
        the mount plate (palm class) and the hanging thumb (a digit) reach into the table."""
        quat = palm_quat(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
        pose = np.concatenate([[0.6, 0.25, C.TABLE_TOP_Z + height], quat])
        return self.place(pose, np.zeros(8))


@pytest.fixture(scope="module")
def placements() -> Placements:
    return Placements()


def _depths(ex: GraspExecutor, data: mujoco.MjData, digit: bool) -> float:
    found = [c.depth for c in ex._world.scan(data) if c.other == "table" and c.digit == digit]
    return max(found, default=0.0)


def test_palm_in_the_table_beyond_3_mm_fails_the_approach_fingers_yield(placements) -> None:
    ex, limit = placements.executor, TrialConfig().table_penetration_max
    assert limit == 0.003 and TrialConfig().digit_table_penetration_max is None
    probe = placements.palm_down(0.02)
    base = 0.02 + _depths(ex, probe, digit=False)  # where the mount plate just touches
    deep, shallow = placements.palm_down(base - 0.0035), placements.palm_down(base - 0.0025)
    assert _depths(ex, deep, False) == pytest.approx(0.0035, abs=1e-6)
    assert _depths(ex, shallow, digit=True) > limit  # the thumb is deeper than the palm's limit
    hit = ex.approach_violation(deep, remaining=0.05)
    assert hit is not None and hit.body == C.HAND_ROOT_BODY and hit.other == "table"
    assert not hit.digit and hit.depth == pytest.approx(0.0035, abs=1e-6)
    assert ex.approach_violation(shallow, remaining=0.05) is None  # palm 2.5 mm, thumb yields
    # at the pre-grasp the robot was placed: a digit in the table has not yielded
    placed = ex.approach_violation(shallow, remaining=0.05, placed=True)
    assert placed is not None and placed.digit and placed.other == "table"
    # with a finger limit, a digit deeper than it fails the approach too
    strict = GraspExecutor(
        placements.model, arm=False, config=TrialConfig(digit_table_penetration_max=0.003)
    )
    assert strict.approach_violation(shallow, remaining=0.05) is not None
    lenient = GraspExecutor(
        placements.model, arm=False, config=TrialConfig(digit_table_penetration_max=0.05)
    )
    assert lenient.approach_violation(shallow, remaining=0.05) is None


def test_hand_object_contact_fails_only_before_the_last_2_cm(placements) -> None:
    ex = placements.executor
    centre = placements.data.body(C.OBJECT_BODY).xpos.copy()
    pose, preshape = side_grasp_pose(centre, 0.035, -0.002)  # the palm 2 mm into the cylinder
    data = placements.place(pose, preshape)
    early = ex.approach_violation(data, remaining=0.021)
    assert early is not None and early.other == "object" and early.part == "hand"
    assert ex.approach_violation(data, remaining=0.019) is None
    assert ex.approach_violation(data, remaining=0.0) is None
    clear, _ = side_grasp_pose(centre, 0.035, 0.01)
    assert ex.approach_violation(placements.place(clear, preshape), remaining=0.1) is None


def test_arm_contact_with_the_object_always_fails() -> None:
    model, data, executor = settled_primitive_scene(calibration_cylinder(), arm=True)
    # the parked arm stands straight up over its base: put the cylinder against link 3
    link = data.body("lbr4/link3").xpos.copy()
    data.joint(C.OBJECT_JOINT).qpos[:3] = link + np.array([0.06, 0.0, 0.0])
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    for remaining in (0.1, 0.0):  # even in the last centimetres
        hit = executor.approach_violation(data, remaining=remaining)
        assert hit is not None and hit.part == "arm" and hit.other == "object", remaining


def test_a_grasp_pose_too_near_the_table_is_refused_by_the_feasibility_check() -> None:
    _model, data, executor = settled_primitive_scene(calibration_cylinder(), arm=False)
    checker = FeasibilityChecker(executor, object_clearance=0.0, table_clearance=0.005)
    quat = palm_quat(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
    preshape = np.array([0.0, 0.3, 0.0, 0.3, 0.0, 0.3, 0.26, 0.0])  # thumb along the palm
    high = np.concatenate([[0.6, 0.25, C.TABLE_TOP_Z + 0.05], quat])
    verdict = checker.check(data, high, preshape)
    assert verdict.reason == "feasible", verdict
    clearance = verdict.table_clearance
    assert clearance is not None and 0.005 < clearance < 0.05
    # the same pose lowered to leave 2 mm: refused for the table (not the object)
    low = high.copy()
    low[2] -= clearance - 0.002
    near = checker.check(data, low, preshape)
    assert near.reason == "grasp_clearance", near
    assert "/table distance 2.0 mm" in near.detail
    assert near.table_clearance == pytest.approx(0.002, abs=1e-6)


def test_a_hand_that_meets_the_object_mid_approach_is_an_approach_collision() -> None:
    _model, data, executor = settled_primitive_scene(calibration_cylinder())
    checker = FeasibilityChecker(executor)
    centre = data.body(C.OBJECT_BODY).xpos.copy()
    deep, preshape = side_grasp_pose(centre, 0.035, -0.05)  # ends 5 cm inside the cylinder
    verdict = checker.check(data, deep, preshape)
    assert verdict.reason == "approach_collision" and "/object" in verdict.detail
