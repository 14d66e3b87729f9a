"""Same seed and action: identical observation bytes and outcome, in and across processes."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from env_helpers import FAST_OBJECTS

import grasp_type_bench  # noqa: F401

SCRIPT = """
import hashlib, json, sys
import numpy as np, gymnasium as gym, grasp_type_bench
env = gym.make("GraspType-v0", object_ids={objects!r})
obs, info = env.reset(seed=123)
rng = np.random.default_rng(0)
env.action_space.seed(5)
action = env.action_space.sample()
obs2, reward, term, trunc, info2 = env.step(action)
print(json.dumps({{"obs": hashlib.sha256(obs["depth"].tobytes()).hexdigest(),
                  "obs2": hashlib.sha256(obs2["depth"].tobytes()).hexdigest(),
                  "info": info2}}, sort_keys=True, default=float))
"""


def _run_here() -> str:
    env = gym.make("GraspType-v0", object_ids=FAST_OBJECTS)
    obs, _info = env.reset(seed=123)
    env.action_space.seed(5)
    action = env.action_space.sample()
    obs2, _reward, _term, _trunc, info2 = env.step(action)
    env.close()
    return json.dumps(
        {
            "obs": hashlib.sha256(obs["depth"].tobytes()).hexdigest(),
            "obs2": hashlib.sha256(obs2["depth"].tobytes()).hexdigest(),
            "info": info2,
        },
        sort_keys=True,
        default=float,
    )


def test_same_seed_same_everything_in_process() -> None:
    env = gym.make("GraspType-v0", object_ids=FAST_OBJECTS)
    obs_a, info_a = env.reset(seed=7)
    obs_b, info_b = env.reset(seed=7)
    assert obs_a["depth"].tobytes() == obs_b["depth"].tobytes()
    assert info_a == info_b
    action = {
        "grasp_type": 1,
        "palm_pose": [0.55, 0.05, 0.72, 0.5, -0.5, 0.5, 0.5],
        "preshape": [0, 0.3, 0, 0.3, 0, 0.3, 1.2, 0.5],
    }
    env.reset(seed=7)
    _o1, _r1, _t1, _tr1, step_a = env.step(action)
    env.reset(seed=7)
    _o2, _r2, _t2, _tr2, step_b = env.step(action)
    assert step_a == step_b
    env.close()


def test_same_seed_same_outcome_across_processes() -> None:
    code = SCRIPT.format(objects=FAST_OBJECTS)
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert other.stdout.strip().splitlines()[-1] == _run_here()


def test_different_seeds_different_poses() -> None:
    env = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1])
    poses = [np.asarray(env.reset(seed=s)[1]["object_pose"]) for s in range(4)]
    env.close()
    for i in range(4):
        for j in range(i + 1, 4):
            assert np.abs(poses[i] - poses[j]).max() > 1e-3


@pytest.mark.parametrize("mode", ["async"])
def test_vector_env_matches_single_env(mode: str) -> None:
    vec = gym.make_vec(
        "GraspType-v0",
        num_envs=2,
        vectorization_mode=mode,
        vector_kwargs={"context": "spawn"},
        object_ids=FAST_OBJECTS,
    )
    try:
        obs, _ = vec.reset(seed=[123, 124])
    finally:
        vec.close()
    here = json.loads(_run_here())
    assert hashlib.sha256(obs["depth"][0].tobytes()).hexdigest() == here["obs"]
