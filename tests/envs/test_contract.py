"""The Gymnasium contract: registration, check_env, vector envs, pickling, errors."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from env_helpers import FAST_OBJECTS, power_side_action, upright_pose
from gymnasium.utils.env_checker import check_env

import grasp_type_bench
from grasp_type_bench.envs.grasp_type_env import GraspTypeEnv
from grasp_type_bench.errors import ConfigError, GraspTypeBenchError, InvalidActionError


@pytest.fixture(scope="module")
def env() -> gym.Env:
    e = gym.make("GraspType-v0", object_ids=FAST_OBJECTS)
    yield e
    e.close()


@pytest.mark.parametrize("env_id", grasp_type_bench.ENV_IDS)
def test_check_env_passes(env_id: str) -> None:
    e = gym.make(env_id, object_ids=FAST_OBJECTS[:1])
    try:
        check_env(e.unwrapped, skip_render_check=True)
    finally:
        e.close()


def test_namespaced_make() -> None:
    e = gym.make("grasp_type_bench:GraspType-v0", object_ids=FAST_OBJECTS[:1])
    assert e.unwrapped.arm is True
    e.close()
    f = gym.make("GraspTypeFloating-v0", object_ids=FAST_OBJECTS[:1])
    assert f.unwrapped.arm is False
    f.close()


def test_observation_layout(env: gym.Env) -> None:
    obs, info = env.reset(seed=3)
    assert obs["depth"].shape == (424, 512) and obs["depth"].dtype == np.float32
    assert obs["intrinsics"].shape == (3, 3) and obs["camera_pose"].shape == (4, 4)
    assert np.isfinite(obs["depth"]).all() and (obs["depth"] > 0).mean() > 0.5
    assert info["object_id"] in FAST_OBJECTS
    assert np.asarray(info["object_pose"]).shape == (4, 4)
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(mode: str) -> None:
    # "spawn": forking a process that holds a GL context can deadlock the child (EGL/Mesa)
    kwargs = {"context": "spawn"} if mode == "async" else {}
    vec = gym.make_vec(
        "GraspType-v0",
        num_envs=2,
        vectorization_mode=mode,
        vector_kwargs=kwargs,
        object_ids=FAST_OBJECTS[:1],
    )
    try:
        obs, _info = vec.reset(seed=[11, 11])
        assert obs["depth"].shape == (2, 424, 512)
        np.testing.assert_array_equal(obs["depth"][0], obs["depth"][1])
        single = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1])
        ref, _ = single.reset(seed=11)
        single.close()
        assert obs["depth"][0].tobytes() == ref["depth"].tobytes()
        actions = vec.action_space.sample()
        _obs, rewards, terminated, _trunc, infos = vec.step(actions)
        assert terminated.all() and rewards.shape == (2,)
        assert "failure_reason" in infos
    finally:
        vec.close()


def test_env_pickles_mid_episode(env: gym.Env) -> None:
    _obs, info = env.reset(
        seed=0, options={"object": FAST_OBJECTS[0], "pose": upright_pose(env, FAST_OBJECTS[0])}
    )
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    try:
        action = power_side_action(env, info)
        _o1, r1, *_rest1, info1 = env.step(action)
        _o2, r2, *_rest2, info2 = clone.step(action)
        assert (r1, info1["failure_reason"], info1["object_rise"]) == (
            r2,
            info2["failure_reason"],
            info2["object_rise"],
        )
    finally:
        clone.close()


def test_step_before_reset_raises() -> None:
    e = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1]).unwrapped
    with pytest.raises(GraspTypeBenchError, match=r"step\(\) called before reset\(\)"):
        e.step(e.action_space.sample())
    e.close()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        (
            "grasp_type",
            7,
            r"action\['grasp_type'\] = 7 \(int\) is invalid; valid: 0 \(precision\), 1 \(power\)",
        ),
        (
            "palm_pose",
            [0.5, 0.0, 0.8, 0, 0, 0, 0],
            r"action\['palm_pose'\] quaternion .* has zero norm",
        ),
        (
            "palm_pose",
            [9.0, 0.0, 0.8, 1, 0, 0, 0],
            r"action\['palm_pose'\] position .* is outside the workspace",
        ),
        (
            "palm_pose",
            [np.nan, 0.0, 0.8, 1, 0, 0, 0],
            r"action\['palm_pose'\] has non-finite values",
        ),
        ("preshape", [0.0] * 7, r"action\['preshape'\] must have 8 values, got shape \(7,\)"),
        (
            "preshape",
            [0.9, 0, 0, 0, 0, 0, 1.0, 0.0],
            r"action\['preshape'\]\[0\] \(hand/index_j0\) = 0.9 rad is outside its limits "
            r"\[-0.47, 0.47\]",
        ),
    ],
)
def test_invalid_actions_name_the_field(
    env: gym.Env, field: str, value: object, message: str
) -> None:
    env.reset(seed=1)
    action = {
        "grasp_type": 1,
        "palm_pose": [0.5, 0.0, 0.8, 1, 0, 0, 0],
        "preshape": [0, 0, 0, 0, 0, 0, 1.0, 0.0],
    }
    action[field] = value
    with pytest.raises(InvalidActionError, match=message):
        env.unwrapped.step(action)


def test_bad_kwargs_are_clear() -> None:
    with pytest.raises(ConfigError, match="spawn_region 'nowhere' unknown"):
        gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], spawn_region="nowhere")
    with pytest.raises(ConfigError, match="render_mode 'human' unsupported"):
        GraspTypeEnv(object_ids=FAST_OBJECTS[:1], render_mode="human")
    with pytest.raises(
        ConfigError, match=r"bad trial fields \['closee'\] in \{'closee': 1\}; valid: "
    ):
        gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], trial={"closee": 1})
    with pytest.raises(ConfigError, match=r"bad physics protocol fields \['dt'\]"):
        gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], physics={"dt": 0.001})
    with pytest.raises(ConfigError, match=r"physics protocol 'v9' not understood; pass one of"):
        gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], physics="v9")
    with pytest.raises(
        ConfigError, match=r"control_period 0.021 s is not a whole number of physics time steps"
    ):
        gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], trial={"control_period": 0.021})
    with pytest.raises(ConfigError, match=r"bad coacd fields \['treshold'\]"):
        gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], coacd={"treshold": 0.1})
    with pytest.raises(ConfigError, match=r"coacd_per_object names '006_mustard_bottle', which"):
        gym.make(
            "GraspType-v0",
            object_ids=FAST_OBJECTS[:1],
            coacd_per_object={"006_mustard_bottle": {"max_convex_hull": 4}},
        )
    # the same controller under either named protocol: 5 or 10 physics steps per update
    for name, steps in (("v1", 5), ("v0", 10)):
        env = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], physics=name)
        assert env.unwrapped.trial_config.substeps(env.unwrapped.physics.timestep) == steps
        env.close()
    nested = gym.make(
        "GraspType-v0", object_ids=FAST_OBJECTS[:1], trial={"close": {"timeout": 1.0}}
    )
    assert nested.unwrapped.trial_config.close.timeout == 1.0
    nested.close()
    with pytest.raises(ConfigError, match="leaves the table top"):
        gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], spawn_region=[[0.0, 2.0], [0.0, 0.1]])


def test_render_modes() -> None:
    e = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], render_mode="rgb_array")
    e.reset(seed=0)
    frame = e.render()  # the free view camera (ViewCamera defaults)
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8 and frame.std() > 1
    e.close()
    e = gym.make(
        "GraspType-v0",
        object_ids=FAST_OBJECTS[:1],
        render_mode="rgb_array",
        render_camera="depth_camera",
    )
    e.reset(seed=0)
    frame = e.render()  # the depth camera's viewpoint and resolution
    assert frame.shape == (424, 512, 3) and frame.dtype == np.uint8 and frame.std() > 1
    e.close()
    e = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], render_mode="depth_array")
    obs, _info = e.reset(seed=0)
    assert np.array_equal(e.render(), obs["depth"])
    e.close()
    with pytest.raises(ConfigError, match="render_fps must be > 0"):
        GraspTypeEnv(object_ids=FAST_OBJECTS[:1], render_fps=0)
    with pytest.raises(ConfigError, match="render_camera 'top' unknown"):
        GraspTypeEnv(object_ids=FAST_OBJECTS[:1], render_camera="top")
    with pytest.raises(ConfigError, match=r"bad render_camera fields \['fov'\]"):
        GraspTypeEnv(object_ids=FAST_OBJECTS[:1], render_camera={"fov": 45})


def test_final_observation_initial_skips_the_render_and_changes_nothing_else() -> None:
    rendered = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1])
    initial = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], final_observation="initial")
    try:
        outs = []
        for e in (rendered, initial):
            obs0, info = e.reset(seed=5, options={"pose": upright_pose(e, FAST_OBJECTS[0])})
            obs1, reward, term, _trunc, out = e.step(power_side_action(e, info))
            assert term and e.observation_space.contains(obs1)
            outs.append((obs0, obs1, reward, out))
        (r0, r1, r_rew, r_out), (i0, i1, i_rew, i_out) = outs
        assert r_out["lift_success"]  # the scene moved: the rendered final image differs
        assert not np.array_equal(r0["depth"], r1["depth"])
        assert np.array_equal(i1["depth"], i0["depth"]) and i1["depth"] is not i0["depth"]
        assert np.array_equal(r0["depth"], i0["depth"])
        assert r_rew == i_rew
        assert {k: v for k, v in r_out.items()} == {k: v for k, v in i_out.items()}
    finally:
        rendered.close()
        initial.close()
    with pytest.raises(ConfigError, match=r"final_observation 'last' unsupported; valid: "):
        GraspTypeEnv(object_ids=FAST_OBJECTS[:1], final_observation="last")


def test_final_observation_initial_survives_pickling_mid_episode() -> None:
    e = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1], final_observation="initial")
    try:
        obs0, info = e.reset(seed=2, options={"pose": upright_pose(e, FAST_OBJECTS[0])})
        clone = pickle.loads(pickle.dumps(e.unwrapped))
        try:
            obs1, *_ = clone.step(power_side_action(e, info))
            assert np.array_equal(obs1["depth"], obs0["depth"])
        finally:
            clone.close()
    finally:
        e.close()
