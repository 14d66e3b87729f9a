"""Every verdict of the trial, on the edge of each rule.

The judgment (:meth:`GraspExecutor.judge`) runs on constructed simulator states: the end state of
one real power grasp (the cylinder held 15 cm up) and the settled scene before it (the cylinder
on the table), with the rest height, the slip since closing and the hold flag set just above or
below each threshold. A few short real trials give the verdicts that end before the judgment and
those that depend on the whole trial (floating hand: each well under a second).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.contacts import ContactReader
from grasp_type_bench.sim.executor import TrialConfig
from grasp_type_bench.sim.outcome import TrialOutcome
from grasp_type_bench.sim.primitives import PrimitiveObject
from grasp_type_bench.sim.scripted import (
    calibration_cylinder,
    settled_primitive_scene,
    side_grasp_pose,
)

CFG = TrialConfig()


class Scene:
    """The floating-hand cylinder scene at rest and after a real, successful power grasp."""

    def __init__(self) -> None:
        model, data, executor = settled_primitive_scene(calibration_cylinder(), arm=False)
        self.model, self.executor = model, executor
        self.resting = _copy(model, data)
        self.rest_z = float(data.body(C.OBJECT_BODY).xpos[2])
        centre = data.body(C.OBJECT_BODY).xpos.copy()
        pose, preshape = side_grasp_pose(centre, radius=0.035, gap=0.01)
        self.outcome = executor.execute(data, GraspType.POWER, pose, preshape)
        self.lifted = data

    def z(self, data: mujoco.MjData) -> float:
        return float(data.body(C.OBJECT_BODY).xpos[2])

    def judge(
        self,
        data: mujoco.MjData,
        planned: str = "power",
        rise: float | None = None,
        slip: float = 0.0,
        held: bool = True,
    ) -> TrialOutcome:
        """Judge ``data`` (a copy) as if the object had risen ``rise`` [m] (None: its real rise)
        and moved ``slip`` [m] in the palm since the fingers closed."""
        data = _copy(self.model, data)
        rest_z = self.rest_z if rise is None else self.z(data) - rise
        closed = self.executor.object_in_palm(data) - np.array([slip, 0.0, 0.0])
        return self.executor.judge(data, planned, rest_z, closed, held)


def _copy(model: mujoco.MjModel, data: mujoco.MjData) -> mujoco.MjData:
    out = mujoco.MjData(model)
    mujoco.mj_copyData(out, model, data)
    return out


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def test_the_real_grasp_is_a_held_power_lift(scene: Scene) -> None:
    out = scene.outcome
    assert out.failure_reason == "none" and out.success and out.lift_success and out.in_hand
    assert out.executed_type == "power" and out.detail == {}
    assert out.object_rise == pytest.approx(CFG.lift_height, abs=0.02)
    # the judgment of that state again gives the same verdict
    again = scene.judge(scene.lifted)
    assert again.failure_reason == "none" and again.lift_success and again.in_hand
    assert again.object_rise == pytest.approx(out.object_rise)


def test_the_rise_must_reach_5_cm(scene: Scene) -> None:
    assert CFG.success_rise == 0.05
    above = scene.judge(scene.lifted, rise=0.0502)
    assert above.lift_success and above.failure_reason == "none"
    assert above.object_rise == pytest.approx(0.0502)
    for rise in (0.0498, 0.03, 0.011):  # just under 5 cm; well above a 1 cm rule
        below = scene.judge(scene.lifted, rise=rise)
        assert not below.lift_success and not below.success, rise
        assert below.failure_reason == "lift_failed"
        assert below.object_rise == pytest.approx(rise)
        assert below.in_hand  # still in the hand: in_hand is not the lift


def test_an_object_touching_the_table_is_not_lifted_however_high_it_rose(scene: Scene) -> None:
    out = scene.judge(scene.resting, rise=0.10)
    assert out.object_rise == pytest.approx(0.10)
    assert not out.lift_success and out.failure_reason == "lift_failed"
    # nothing touches it but the table: no executed type, not in the hand although it never slid
    assert out.executed_type == "none" and out.contacts == {}
    assert not out.in_hand and out.object_displacement_in_palm == pytest.approx(0.0)


def test_the_object_must_touch_the_hand_through_the_hold(scene: Scene) -> None:
    dropped = scene.judge(scene.lifted, held=False)
    assert not dropped.lift_success and dropped.failure_reason == "lift_failed"
    assert dropped.detail == {"held": False}
    assert scene.judge(scene.lifted, held=True).detail == {}


def test_the_hold_reports_whether_the_hand_kept_touching_the_object(scene: Scene) -> None:
    # held 15 cm up in the hand: touched at every control period, and still lifted after
    lifted = _copy(scene.model, scene.lifted)
    assert scene.executor.hold(lifted) is True
    assert scene.judge(lifted).failure_reason == "none"
    # the cylinder on the table with the hand parked away: never touched
    resting = _copy(scene.model, scene.resting)
    assert scene.executor.hold(resting) is False


def test_a_lift_with_the_other_type_is_wrong_type(scene: Scene) -> None:
    out = scene.judge(scene.lifted, planned="precision")
    assert out.lift_success and out.executed_type == "power"
    assert out.failure_reason == "wrong_type"
    assert not out.type_match and not out.success
    assert out.to_info()["success"] is False and out.to_info()["type_match"] is False
    # a failed lift is lift_failed whatever the type
    assert scene.judge(scene.lifted, planned="precision", rise=0.03).failure_reason == (
        "lift_failed"
    )


def test_in_hand_needs_hand_contact_and_under_3_cm_of_slip(scene: Scene) -> None:
    assert CFG.in_hand_slip == 0.03
    kept = scene.judge(scene.lifted, slip=0.0298)
    assert kept.in_hand and kept.object_displacement_in_palm == pytest.approx(0.0298)
    slid = scene.judge(scene.lifted, slip=0.0302)
    assert not slid.in_hand and slid.object_displacement_in_palm == pytest.approx(0.0302)
    # slip is reported, not judged: the lift and the type stand
    assert slid.lift_success and slid.failure_reason == "none" and slid.success


def test_the_executed_type_and_contacts_come_from_the_end_state(scene: Scene) -> None:
    out = scene.judge(scene.lifted)
    forces = ContactReader(scene.model).hand_object(_copy(scene.model, scene.lifted))
    assert forces and out.contacts
    assert sum(out.contacts.values()) == pytest.approx(sum(f for _, f in forces))
    assert set(out.contacts) == {name for name, _ in forces}


# ------------------------------------------------------------------ short real trials
def _trial(
    obj: PrimitiveObject,
    grasp_type: GraspType,
    gap: float = 0.01,
    arm: bool = False,
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> TrialOutcome:
    _model, data, executor = settled_primitive_scene(obj, arm=arm)
    centre = data.body(C.OBJECT_BODY).xpos.copy() + np.asarray(offset)
    pose, preshape = side_grasp_pose(centre, radius=obj.size[0], gap=gap)
    return executor.execute(data, grasp_type, pose, preshape)


def test_a_precision_plan_that_wraps_the_object_lifts_it_as_power_wrong_type() -> None:
    # the pinch controller on a side pose with the palm against the cylinder: palm contact
    out = _trial(calibration_cylinder(), GraspType.PRECISION, gap=-0.003)
    assert out.planned_type == "precision" and out.executed_type == "power"
    assert out.lift_success and out.failure_reason == "wrong_type" and not out.success


def test_a_cylinder_too_heavy_to_hold_is_lift_failed() -> None:
    out = _trial(PrimitiveObject(kind="cylinder", size=(0.035, 0.1), mass=20.0), GraspType.POWER)
    assert out.failure_reason == "lift_failed" and not out.lift_success
    assert out.object_rise < CFG.success_rise and not out.in_hand


def test_closing_on_air_is_no_contact_and_rise_is_measured() -> None:
    out = _trial(calibration_cylinder(), GraspType.POWER, offset=(0.0, 0.3, 0.0))
    assert out.failure_reason == "no_contact"
    assert out.executed_type == "none" and not out.lift_success and not out.in_hand
    assert out.object_rise == pytest.approx(0.0, abs=1e-3) and out.steps > 0


def test_an_unreachable_pose_is_unreachable() -> None:
    out = _trial(calibration_cylinder(), GraspType.POWER, arm=True, offset=(0.8, 0.0, 0.3))
    assert out.failure_reason == "unreachable" and out.steps == 0
    assert out.object_rise == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("what", ["qvel", "qpos"])
def test_a_non_finite_start_state_is_sim_unstable(what: str) -> None:
    model, data, executor = settled_primitive_scene(calibration_cylinder(), arm=False)
    centre = data.body(C.OBJECT_BODY).xpos.copy()
    joint = model.joint(C.OBJECT_JOINT)
    if what == "qpos":
        data.qpos[joint.qposadr[0]] = np.nan
    else:
        data.qvel[joint.dofadr[0]] = np.nan
    pose, preshape = side_grasp_pose(centre, radius=0.035, gap=0.01)
    out = executor.execute(data, GraspType.POWER, pose, preshape)
    assert out.failure_reason == "sim_unstable" and not out.lift_success
    assert np.isfinite(out.object_rise)


def test_a_velocity_mujoco_resets_is_sim_unstable_not_a_trial_from_the_reset_state() -> None:
    # MuJoCo meets the huge velocity at the first step, warns (mjWARN_BADQVEL) and resets the
    # data to the model's defaults: the trial must end there, not go on from that state
    model, data, executor = settled_primitive_scene(calibration_cylinder(), arm=False)
    centre = data.body(C.OBJECT_BODY).xpos.copy()
    data.qvel[model.joint(C.OBJECT_JOINT).dofadr[0]] = 1e12
    pose, preshape = side_grasp_pose(centre, radius=0.035, gap=0.01)
    out = executor.execute(data, GraspType.POWER, pose, preshape)
    assert out.failure_reason == "sim_unstable"
    assert "diverged" in out.detail["error"]
