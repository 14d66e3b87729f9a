"""The flat Box action wrapper: layout, the inverse, SB3's env checker and a short PPO run.

SB3 comes with the optional ``rl`` extra; its tests skip without it. The PPO run uses the
floating hand, a built-in object, a small depth image and short trial phases to stay fast.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from env_helpers import FAST_OBJECTS, power_side_action, upright_pose

from grasp_type_bench.envs import FlatGraspAction
from grasp_type_bench.envs.wrappers import DEFAULT_POSITION_BOUNDS, FLAT_ACTION_SIZE
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.sim.constants import PRESHAPE_LIMITS

#: Short trial phases and a 64 x 53 depth image (same 60 deg field of view): cheap steps.
FAST_TRIAL = {
    "approach_time": 0.2,
    "lift_time": 0.2,
    "hold_time": 0.1,
    "settle_time": 0.04,
    "stiffen_time": 0.04,
    "close": {"timeout": 0.4},
}
SMALL_CAMERA = {"width": 64, "height": 53, "focal_px": 45.7}


def _env(**kwargs) -> FlatGraspAction:
    return FlatGraspAction(
        gym.make(
            "GraspTypeFloating-v0",
            object_ids=FAST_OBJECTS[:1],
            final_observation="initial",
            camera=SMALL_CAMERA,
            trial=FAST_TRIAL,
            **kwargs,
        )
    )


@pytest.fixture(scope="module")
def flat() -> FlatGraspAction:
    env = _env()
    yield env
    env.close()


def test_layout_and_the_inverse(flat: FlatGraspAction) -> None:
    space = flat.action_space
    assert isinstance(space, gym.spaces.Box) and space.shape == (FLAT_ACTION_SIZE,)
    assert space.low.min() == -1.0 and space.high.max() == 1.0
    lo, hi = np.asarray(DEFAULT_POSITION_BOUNDS)
    # corners and centres map onto the documented ranges
    a = -np.ones(16)
    a[4:8] = [1.0, 0.0, 0.0, 0.0]  # qw = 1
    d = flat.action(a)
    assert d["grasp_type"] == 0 and np.allclose(d["palm_pose"][:3], lo)
    assert np.allclose(d["palm_pose"][3:], [1, 0, 0, 0]) and np.allclose(
        d["preshape"], PRESHAPE_LIMITS[:, 0]
    )
    d = flat.action(np.ones(16))
    assert d["grasp_type"] == 1 and np.allclose(d["palm_pose"][:3], hi)
    assert np.allclose(d["palm_pose"][3:], [0.5, 0.5, 0.5, 0.5])
    assert flat.action(np.r_[-0.01, np.zeros(15)])["grasp_type"] == 0
    assert flat.action(np.r_[0.0, np.zeros(15)])["grasp_type"] == 1
    assert np.allclose(flat.action(np.zeros(16))["palm_pose"][3:], [1, 0, 0, 0])  # zero quat
    # dict -> flat -> dict is the identity; flat -> dict -> flat up to the type's bin centre
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, 16)
        a[4] = abs(a[4])
        a[4:8] /= np.linalg.norm(a[4:8])
        back = flat.reverse_action(flat.action(a))
        assert back.dtype == np.float32 and space.contains(back)
        assert back[0] == (-0.5 if a[0] < 0 else 0.5)
        assert np.allclose(back[1:], a[1:], atol=1e-6)
        d = flat.action(a)
        again = flat.action(flat.reverse_action(d))
        assert again["grasp_type"] == d["grasp_type"]
        assert np.allclose(again["palm_pose"], d["palm_pose"], atol=1e-6)
        assert np.allclose(again["preshape"], d["preshape"], atol=1e-6)
    with pytest.raises(ConfigError, match="position_bounds must be"):
        FlatGraspAction(flat.env, position_bounds=[[0, 0, 0], [0, 1, 1]])


def test_a_scripted_grasp_through_the_flat_action(flat: FlatGraspAction) -> None:
    obj = FAST_OBJECTS[0]
    _obs, info = flat.reset(seed=1, options={"object": obj, "pose": upright_pose(flat, obj)})
    action = power_side_action(flat, info)
    _obs, _r, term, _t, out = flat.step(flat.reverse_action(action))
    assert term and out["planned_type"] == "power" and out["failure_reason"] != "unreachable"


def test_sb3_check_env_passes(flat: FlatGraspAction) -> None:
    env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env_checker.check_env(flat, warn=False)


def test_ppo_runs_a_few_hundred_steps() -> None:
    sb3 = pytest.importorskip("stable_baselines3")
    import torch

    torch.set_num_threads(1)
    env = _env()
    try:
        model = sb3.PPO(
            "MultiInputPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0, device="cpu"
        )
        model.learn(total_timesteps=256)
        assert model.num_timesteps == 256
        obs, _info = env.reset(seed=0)
        action, _state = model.predict(obs, deterministic=True)
        assert env.action_space.contains(action.astype(np.float32))
    finally:
        env.close()
