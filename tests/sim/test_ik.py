"""Arm IK (dm_control's damped least squares on MuJoCo's linear algebra, on a contact-free copy)
and the driver's choice of configuration."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from dm_control import mujoco as dm_mujoco
from dm_control.utils import inverse_kinematics as dm_ik

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim import ik as ik_module
from grasp_type_bench.sim.driver import ArmDriver
from grasp_type_bench.sim.ik import ArmIK
from grasp_type_bench.sim.primitives import PrimitiveObject
from grasp_type_bench.sim.scene import build_model
from grasp_type_bench.sim.scripted import side_grasp_pose


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return build_model(PrimitiveObject(kind="cylinder", size=(0.035, 0.1), mass=0.5))


def _palm_path() -> list[np.ndarray]:
    pose, _preshape = side_grasp_pose(np.array([0.6, 0.0, C.TABLE_TOP_Z + 0.08]), 0.035, 0.01)
    return [np.concatenate([pose[:3] - [0.1 - 0.02 * k, 0.0, 0.0], pose[3:7]]) for k in range(6)]


def _palm_at(model: mujoco.MjModel, arm_q: np.ndarray) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[[model.joint(j).qposadr[0] for j in C.ARM_JOINTS]] = arm_q
    mujoco.mj_kinematics(model, data)
    return data.site(C.PALM_SITE).xpos.copy()


@pytest.mark.parametrize("waypoint", range(6))
def test_solutions_match_dm_controls_solver_on_the_full_model(
    model: mujoco.MjModel, waypoint: int
) -> None:
    # The same algorithm as dm_control's qpos_from_site_pose (steps, damping, stopping rules),
    # computed with MuJoCo's linear algebra instead of numpy's: the same solution up to
    # round-off. The solver's copy has contacts off (its mj_fwdPosition then skips collisions);
    # the kinematics are those of the full scene.
    flags = model.opt.disableflags
    target = _palm_path()[waypoint]
    ours = ArmIK(model)._solve_from(target[:3], target[3:7], np.asarray(C.ARM_HOME_QPOS))
    assert model.opt.disableflags == flags  # the caller's model is untouched
    physics = dm_mujoco.Physics.from_model(dm_mujoco.wrapper.MjModel(model))
    qadr = [model.joint(j).qposadr[0] for j in C.ARM_JOINTS]
    physics.data.qpos[:] = 0.0
    physics.data.qpos[qadr] = C.ARM_HOME_QPOS
    dm_ik.qpos_from_site_pose(
        physics,
        C.PALM_SITE,
        target_pos=target[:3],
        target_quat=target[3:7] / np.linalg.norm(target[3:7]),
        joint_names=list(C.ARM_JOINTS),
        tol=1e-10,
        max_steps=100,
        inplace=True,
    )
    reference = (np.array(physics.data.qpos[qadr]) + np.pi) % (2 * np.pi) - np.pi
    assert ours.success
    np.testing.assert_allclose(ours.qpos, reference, rtol=0, atol=1e-9)
    assert ours.position_error < 1e-6 and ours.rotation_error < 1e-6


def test_repeated_targets_hit_the_bounded_cache(
    model: mujoco.MjModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(ik_module, "_CACHE_SIZE", 3)
    ik = ArmIK(model)
    path = _palm_path()
    first = ik.solve(path[0][:3], path[0][3:7])
    assert ik.solve(path[0][:3], path[0][3:7]) is first
    assert np.linalg.norm(_palm_at(model, first.qpos) - path[0][:3]) < 2e-3
    for pose in path[1:]:
        ik.solve(pose[:3], pose[3:7])
    assert len(ik._cache) == 3  # the oldest targets left


def test_the_driver_takes_the_next_seed_whose_configuration_is_accepted(
    model: mujoco.MjModel,
) -> None:
    driver = ArmDriver(model)
    path = _palm_path()
    default = driver.plan(path)
    assert default is not None and len(default) == len(path)
    same = driver.plan(path, accept=lambda q: True)  # the same first choice
    assert same is not None
    np.testing.assert_array_equal(np.array(same), np.array(default))
    other = driver.plan(path, accept=lambda q: not np.allclose(q, default[0], atol=1e-3))
    assert other is not None and not np.allclose(other[0], default[0], atol=1e-3)
    for q, pose in zip(other, path, strict=True):  # another arm configuration, the same palm
        assert np.linalg.norm(_palm_at(model, q) - pose[:3]) < 2e-3
    assert driver.plan(path, accept=lambda q: False) is None
