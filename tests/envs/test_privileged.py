"""The privileged ground truth: absent unless asked for, never handed to an ordinary planner by the
bench, and a faithful copy of the trial's start (simulate == step)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import grasp_type_bench  # noqa: F401
from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.runner import make_task
from grasp_type_bench.bench.trial import is_privileged, run_trial
from grasp_type_bench.envs.privileged import PrivilegedState
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners import registry
from grasp_type_bench.planners.base import GraspPlan
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.scripted import palm_quat

OBJECT = "builtin/mustard_bottle"


def _side_action(info: dict[str, Any]) -> dict[str, Any]:
    pose = np.asarray(info["object_pose"])
    pos = pose[:3, 3] + np.array([-0.09, 0.045, 0.1])
    quat = palm_quat(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    return {
        "grasp_type": 1,
        "palm_pose": np.concatenate([pos, quat]),
        "preshape": np.array([0.0, 0.3, 0.0, 0.3, 0.0, 0.3, 1.3, 0.6]),
    }


def test_privileged_state_is_absent_unless_asked_for() -> None:
    env = gym.make("GraspType-v0", object_ids=[OBJECT])
    try:
        _obs, info = env.reset(seed=3)
        assert "privileged" not in info
        assert not env.unwrapped.privileged
    finally:
        env.close()
    with pytest.raises(ConfigError, match="privileged must be True or False"):
        gym.make("GraspType-v0", object_ids=[OBJECT], privileged="yes")


def test_simulate_gives_the_outcome_of_step() -> None:
    env = gym.make("GraspType-v0", object_ids=[OBJECT], privileged=True)
    try:
        _obs, info = env.reset(seed=3)
        priv = info["privileged"]
        assert isinstance(priv, PrivilegedState)
        assert priv.object_id == OBJECT and priv.arm
        np.testing.assert_allclose(priv.object_pose, info["object_pose"])
        action = _side_action(info)
        simulated = priv.simulate(action)
        again = priv.simulate(action)  # copies: the start state is untouched
        stepped = env.step(action)[4]
        for key in ("failure_reason", "executed_type", "lift_success", "object_rise", "steps"):
            assert simulated[key] == stepped[key] == again[key], key
        verdict = priv.check(action["palm_pose"], action["preshape"])
        # the static check and the trial agree on reach
        assert (verdict.reason == "unreachable") == (stepped["failure_reason"] == "unreachable")
    finally:
        env.close()


class _Snoop:
    """Records whether the bench offered it the ground truth (it must not)."""

    name = "test-snoop"
    version = "0"
    supported_types = (GraspType.PRECISION, GraspType.POWER)
    seen: list[bool] = []  # noqa: RUF012

    def reset(self, seed: int | None = None) -> None:
        del seed

    def plan(self, observation: Any, grasp_type: Any = None, **kwargs: Any) -> GraspPlan:
        type(self).seen.append("privileged" in kwargs)
        pose = np.array([0.6, 0.0, 0.9, 0.0, 1.0, 0.0, 0.0])
        return GraspPlan(GraspType.POWER, pose, np.array([0, 0, 0, 0, 0, 0, 0.3, 0.0]))


@pytest.fixture
def snoop() -> Any:
    registry._REGISTRY.register("test-snoop")(_Snoop)
    yield _Snoop
    registry._REGISTRY._entries.pop("test-snoop", None)


def test_the_bench_gives_the_ground_truth_only_to_privileged_planners(snoop: Any) -> None:
    from grasp_type_bench.planners import make_planner

    protocol = get_protocol("smoke")
    record = run_trial(make_task(protocol, "test-snoop", "power", protocol.object_ids[0], 0, 0))
    assert snoop.seen == [False]
    assert record["planner"] == "test-snoop"
    assert not is_privileged(make_planner("heuristic"))
    assert is_privileged(make_planner("oracle"))
    assert C.TABLE_TOP_Z > 0  # the scene's table (the trial ran in it)
