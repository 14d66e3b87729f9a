"""The robot does what it is told: fingers reach commanded angles, the arm holds under gravity,
a scripted power grasp lifts and holds a cylinder without creeping."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.executor import GraspExecutor
from grasp_type_bench.sim.primitives import PrimitiveObject
from grasp_type_bench.sim.scene import build_model
from grasp_type_bench.sim.scripted import (
    calibration_cylinder,
    settled_primitive_scene,
    side_grasp_pose,
    top_grasp_pose,
)


def _home(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    for joint, q in zip(C.ARM_JOINTS, C.ARM_HOME_QPOS, strict=True):
        data.joint(joint).qpos = q
        data.actuator(joint).ctrl = q
    for joint in C.HAND_JOINTS:
        lo = model.joint(joint).range[0]
        q = max(lo, 0.0)
        data.joint(joint).qpos = q
        data.actuator(joint).ctrl = q
    mujoco.mj_forward(model, data)


@pytest.mark.parametrize("finger", C.FINGERS)
def test_each_finger_reaches_command_in_free_space(finger: str) -> None:
    model = build_model()
    data = mujoco.MjData(model)
    _home(model, data)
    joints = [j for j in C.HAND_JOINTS if j.startswith(f"{C.HAND_PREFIX}{finger}_")]
    targets = {}
    for joint in joints:
        lo, hi = model.joint(joint).range
        targets[joint] = lo + 0.6 * (hi - lo)
        data.actuator(joint).ctrl = targets[joint]
    mujoco.mj_step(model, data, nstep=round(1.5 / model.opt.timestep))
    for joint, target in targets.items():
        assert data.joint(joint).qpos[0] == pytest.approx(target, abs=0.02), joint
    others = [j for j in C.HAND_JOINTS if j not in targets]
    for joint in others:  # the other fingers stay where they were
        assert abs(data.joint(joint).qpos[0] - data.actuator(joint).ctrl[0]) < 0.02


def test_arm_holds_home_pose_under_gravity() -> None:
    model = build_model()
    data = mujoco.MjData(model)
    _home(model, data)
    start = data.site(C.PALM_SITE).xpos.copy()
    mujoco.mj_step(model, data, nstep=round(2.0 / model.opt.timestep))
    drift = np.linalg.norm(data.site(C.PALM_SITE).xpos - start)
    assert drift < 1e-3


def _settled_cylinder(
    arm: bool,
) -> tuple[mujoco.MjModel, mujoco.MjData, GraspExecutor, PrimitiveObject]:
    obj = calibration_cylinder()
    model, data, executor = settled_primitive_scene(obj, arm=arm)
    return model, data, executor, obj


@pytest.mark.parametrize("arm", [True, False], ids=["arm", "floating"])
def test_scripted_power_grasp_lifts_and_holds_cylinder(arm: bool) -> None:
    model, data, executor, obj = _settled_cylinder(arm)
    center = data.body(C.OBJECT_BODY).xpos.copy()
    pose, preshape = side_grasp_pose(center, radius=obj.size[0], gap=0.01)
    outcome = executor.execute(data, GraspType.POWER, pose, preshape)
    assert outcome.failure_reason == "none", outcome
    assert outcome.lift_success and outcome.in_hand
    assert outcome.executed_type == "power"
    assert outcome.object_rise == pytest.approx(0.15, abs=0.02)
    # creep: object relative to the palm over a further 2 s hold, and finger-object penetration
    palm = data.site(C.PALM_SITE)
    rel0 = palm.xmat.reshape(3, 3).T @ (data.body(C.OBJECT_BODY).xpos - palm.xpos)
    worst = 0.0
    obj_body = model.body(C.OBJECT_BODY).id
    chunk = executor.config.substeps(model.opt.timestep)
    for _ in range(round(2.0 / (chunk * model.opt.timestep))):  # 2 s
        mujoco.mj_step(model, data, nstep=chunk)
        for i in range(data.ncon):
            con = data.contact[i]
            bodies = {model.geom_bodyid[con.geom1], model.geom_bodyid[con.geom2]}
            if obj_body in bodies:
                worst = max(worst, -con.dist)
    rel1 = palm.xmat.reshape(3, 3).T @ (data.body(C.OBJECT_BODY).xpos - palm.xpos)
    assert np.linalg.norm(rel1 - rel0) < 1e-3, "grasp creeps more than 1 mm over 2 s"
    assert worst < 1e-3, f"finger-object penetration {worst * 1000:.2f} mm"


def test_closing_on_air_is_a_failed_grasp() -> None:
    _model, data, executor, _obj = _settled_cylinder(True)
    pose, preshape = top_grasp_pose(np.array([0.55, -0.2, C.TABLE_TOP_Z]), height=0.0, standoff=0.2)
    outcome = executor.execute(data, GraspType.POWER, pose, preshape)
    assert outcome.failure_reason == "no_contact"
    assert not outcome.lift_success


def test_grasp_inside_table_is_a_clean_failure() -> None:
    _model, data, executor, _obj = _settled_cylinder(True)
    pose, preshape = side_grasp_pose(np.array([0.75, 0.0, C.TABLE_TOP_Z - 0.08]), 0.035, 0.01)
    outcome = executor.execute(data, GraspType.POWER, pose, preshape)
    assert outcome.failure_reason in ("pregrasp_collision", "unreachable")
