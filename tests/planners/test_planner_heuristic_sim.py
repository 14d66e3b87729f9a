"""Planners in GraspType-v0 on the paper's objects (real YCB meshes from the data root).

The heuristic's rows here are the numbers recorded in docs/planners.md (heuristic baseline):
the same 8 objects x 5 seeded poses x 2 grasp types.
"""

from __future__ import annotations

from collections import Counter

import gymnasium as gym
import numpy as np
import pytest

import grasp_type_bench  # noqa: F401  (registers GraspType-v0)
from grasp_type_bench.errors import AssetNotFoundError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.objects import object_set
from grasp_type_bench.planners import available_planners, make_planner
from grasp_type_bench.planners.errors import NoFeasiblePlanError
from grasp_type_bench.sim.outcome import FailureReason

pytestmark = [pytest.mark.ycb, pytest.mark.slow]

PAPER = object_set("paper")
POSES = range(5)


@pytest.fixture(scope="module")
def env(ycb_root):
    env = gym.make("GraspType-v0", object_set="paper", ycb_root=str(ycb_root))
    yield env
    env.close()


@pytest.mark.parametrize("name", [i.name for i in available_planners() if i.name != "oracle"])
def test_every_planner_gives_a_valid_action_on_a_real_observation(env, name: str) -> None:
    try:
        planner = make_planner(name)
    except AssetNotFoundError as exc:
        pytest.skip(f"planner {name!r} cannot be built with its defaults: {exc}")
    obs, _ = env.reset(seed=0, options={"object": "006_mustard_bottle"})
    assert env.observation_space.contains(obs)
    for gtype in planner.supported_types:
        planner.reset(1)
        plan = planner.plan(obs, gtype)
        action = plan.to_action()
        assert env.action_space.contains(action), action
        planner.reset(1)
        again = planner.plan(obs, gtype)
        assert np.array_equal(plan.palm_pose, again.palm_pose)
        assert np.array_equal(plan.preshape, again.preshape)


def test_heuristic_runs_on_the_paper_objects(env) -> None:
    planner = make_planner("heuristic")
    outcomes: dict[GraspType, Counter[str]] = {t: Counter() for t in GraspType}
    successes: Counter[GraspType] = Counter()
    for object_id in PAPER:
        for seed in POSES:
            for gtype in GraspType:
                obs, _ = env.reset(seed=seed, options={"object": object_id})
                planner.reset(seed)
                try:
                    plan = planner.plan(obs, gtype)
                except NoFeasiblePlanError:
                    outcomes[gtype]["no_feasible_plan"] += 1
                    continue
                _, reward, terminated, _, info = env.step(plan.to_action())
                assert terminated  # one step is one trial
                assert info["planned_type"] == gtype.label
                reason = FailureReason(info["failure_reason"])  # from the closed list
                assert reason != FailureReason.SIM_UNSTABLE, (object_id, seed, gtype)
                assert reward == (1.0 if reason == FailureReason.NONE else 0.0)
                outcomes[gtype][reason.value] += 1
                successes[gtype] += int(reward)
    for gtype in GraspType:
        assert sum(outcomes[gtype].values()) == len(PAPER) * len(POSES)
        # A mix of outcomes, not one failure mode for everything.
        assert len(outcomes[gtype]) >= 2, outcomes
