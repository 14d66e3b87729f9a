"""The oracle: deterministic for a seed, refuses to plan blind, and its success is the env's."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import grasp_type_bench  # noqa: F401
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners import make_planner
from grasp_type_bench.planners.candidates import CandidateConfig, sample_candidates
from grasp_type_bench.planners.errors import PlannerInputError
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.poses import quat_to_matrix

OBJECT = "builtin/chips_can"


@pytest.fixture(scope="module")
def env() -> gym.Env:
    env = gym.make("GraspType-v0", object_ids=[OBJECT], privileged=True)
    yield env
    env.close()


def test_oracle_needs_the_privileged_state(env: gym.Env) -> None:
    obs, _info = env.reset(seed=1)
    with pytest.raises(PlannerInputError, match="privileged=True"):
        make_planner("oracle").plan(obs, GraspType.POWER)


def test_oracle_is_deterministic_and_its_verdict_is_the_envs(env: gym.Env) -> None:
    oracle = make_planner("oracle", k=3, candidates=24)
    plans = []
    for _ in range(2):
        obs, info = env.reset(seed=1)
        oracle.reset(seed=11)
        plans.append(oracle.plan(obs, GraspType.POWER, privileged=info["privileged"]))
    np.testing.assert_array_equal(plans[0].palm_pose, plans[1].palm_pose)
    np.testing.assert_array_equal(plans[0].preshape, plans[1].preshape)
    assert plans[0].diagnostics == plans[1].diagnostics
    out = env.step(plans[1].to_action())[4]
    assert out["success"] == plans[1].diagnostics["found_success"]
    assert plans[1].diagnostics["checked"] >= plans[1].diagnostics["simulated"]


def test_candidates_follow_the_seed_and_the_type() -> None:
    pts = np.random.default_rng(0).uniform([0.6, -0.04, 0.59], [0.68, 0.04, 0.79], (500, 3))
    a = sample_candidates(pts, C.TABLE_TOP_Z, GraspType.PRECISION, np.random.default_rng(5), 20)
    b = sample_candidates(pts, C.TABLE_TOP_Z, GraspType.PRECISION, np.random.default_rng(5), 20)
    assert len(a) == len(b) > 10
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.palm_pose, y.palm_pose)
    power = sample_candidates(
        pts, C.TABLE_TOP_Z, GraspType.POWER, np.random.default_rng(5), 20, CandidateConfig()
    )
    assert {c.grasp_type for c in power} == {GraspType.POWER}
    # with the arm, side grasps come from the robot's side of the object
    robot = sample_candidates(
        pts, C.TABLE_TOP_Z, GraspType.POWER, np.random.default_rng(5), 40, robot_xy=(0.0, 0.0)
    )
    sides = [c for c in robot if c.kind == "side"]
    centre = np.array([0.64, 0.0])
    to_robot = -centre / np.linalg.norm(centre)
    for c in sides:
        approach = quat_to_matrix(c.palm_pose[3:])[:2, 0]  # palm +x, horizontal part
        back = -approach / np.linalg.norm(approach)  # from the object toward the palm
        assert back @ to_robot > np.cos(np.radians(CandidateConfig().azimuth_span)) - 1e-9
    assert sides
