"""Physics sanity on real YCB meshes (from $GRASP_TYPE_BENCH_YCB) and failure handling."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from env_helpers import power_side_action, upright_pose, world_bounds

import grasp_type_bench  # noqa: F401
from grasp_type_bench.errors import ObjectSettleError
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.poses import pose_to_matrix
from grasp_type_bench.sim.scripted import palm_quat, pinch_grasp_pose

YCB_OBJECTS = ["019_pitcher_base", "006_mustard_bottle", "005_tomato_soup_can"]


@pytest.fixture(scope="module")
def ycb_env(ycb_root: Path) -> gym.Env:
    env = gym.make("GraspType-v0", object_ids=YCB_OBJECTS, ycb_root=str(ycb_root))
    yield env
    env.close()


def _reset_upright(env: gym.Env, object_id: str) -> dict:
    _obs, info = env.reset(
        seed=0, options={"object": object_id, "pose": upright_pose(env, object_id)}
    )
    return info


@pytest.mark.parametrize("object_id", ["019_pitcher_base", "006_mustard_bottle"])
def test_scripted_power_grasp_lifts_ycb_object(ycb_env: gym.Env, object_id: str) -> None:
    info = _reset_upright(ycb_env, object_id)
    _obs, reward, terminated, truncated, out = ycb_env.step(power_side_action(ycb_env, info))
    assert terminated and not truncated  # the env ends the episode itself: no time limit
    assert out["failure_reason"] == "none", out
    assert out["lift_success"] and out["in_hand"] and out["executed_type"] == "power"
    assert reward == 1.0
    assert out["object_rise"] > 0.1


@pytest.mark.parametrize(
    ("object_id", "top", "preshape"),
    [
        ("005_tomato_soup_can", True, [0, 0.6, 0, 0.6, 0, 0.6, 1.3, 0.6]),
        ("006_mustard_bottle", False, [0, 0.4, 0, 0.4, 0, 0.4, 1.396, 0.6]),
    ],
)
def test_fingertip_pinch_on_a_ycb_object_is_a_held_precision_grasp(
    ycb_env: gym.Env, object_id: str, top: bool, preshape: list[float]
) -> None:
    info = _reset_upright(ycb_env, object_id)
    lo, hi = world_bounds(ycb_env, object_id, np.asarray(info["object_pose"]))
    centre = (lo + hi) / 2.0
    if top:  # the pinch point 3 cm below the lid, the thumb opposing the finger tips across it
        centre[2] = hi[2] - 0.03
    pose, shape = pinch_grasp_pose(centre, np.array(preshape), top=top)
    _obs, reward, _term, _trunc, out = ycb_env.step(
        {"grasp_type": 0, "palm_pose": pose, "preshape": shape}
    )
    assert out["lift_success"] and out["object_rise"] > 0.1, out
    assert out["executed_type"] == "precision", out["contacts"]
    # fingertips only: the distal links, the thumb's among them, carry every contact
    assert all(name.endswith("_link3") for name in out["contacts"])
    assert "hand/thumb_link3" in out["contacts"]
    assert reward == 1.0


def test_closing_on_air_fails(ycb_env: gym.Env) -> None:
    _reset_upright(ycb_env, "006_mustard_bottle")
    pos = np.array([0.55, -0.25, C.TABLE_TOP_Z + 0.2])
    quat = palm_quat(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
    action = {
        "grasp_type": 1,
        "palm_pose": np.concatenate([pos, quat]),
        "preshape": np.array([0, 0.3, 0, 0.3, 0, 0.3, 1.0, 0.5]),
    }
    _obs, reward, _term, _trunc, out = ycb_env.step(action)
    assert not out["lift_success"] and reward == 0.0
    assert out["failure_reason"] == "no_contact"


def test_grasp_inside_table_fails_cleanly(ycb_env: gym.Env) -> None:
    _reset_upright(ycb_env, "006_mustard_bottle")
    pos = np.array([0.7, 0.0, C.TABLE_TOP_Z - 0.05])
    quat = palm_quat(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    action = {
        "grasp_type": 1,
        "palm_pose": np.concatenate([pos, quat]),
        "preshape": np.array([0, 0, 0, 0, 0, 0, 1.0, 0]),
    }
    _obs, _reward, _term, _trunc, out = ycb_env.step(action)
    assert out["failure_reason"] in ("pregrasp_collision", "unreachable")


def test_sim_blowup_is_a_failed_trial_and_env_recovers() -> None:
    # v0's 2 ms step with one solver iteration and impratio 100 (and MuJoCo's default table
    # contact): settles, then diverges once the fingers squeeze (at v1's 4 ms step, or with the
    # stiff table of v2, it diverges while settling)
    unstable = {
        "name": "unstable-test",
        "timestep": 0.002,
        "object_solref": [0.004, 1.0],
        "solver_iterations": 1,
        "impratio": 100.0,
        "table_solref": None,
    }
    env = gym.make("GraspType-v0", object_ids=["builtin/chips_can"], physics=unstable)
    try:
        info = _reset_upright(env, "builtin/chips_can")
        _obs, reward, terminated, _trunc, out = env.step(
            power_side_action(env, info, thumb_rotation=1.396)
        )
        assert terminated and reward == 0.0
        assert out["failure_reason"] == "sim_unstable", out
        obs, _info = env.reset(seed=1)
        assert np.isfinite(obs["depth"]).all()
    finally:
        env.close()


def test_rolling_objects_come_to_rest_or_are_replaced(ycb_root: Path) -> None:
    # cans and markers lying on their side roll: the env settles longer or re-draws the placement
    env = gym.make(
        "GraspType-v0",
        object_ids=["005_tomato_soup_can"],
        spawn_region="train",
        ycb_root=str(ycb_root),
    )
    try:
        attempts = [env.reset(seed=s)[1]["spawn"]["placement_attempts"] for s in range(12)]
        assert all(1 <= a <= 5 for a in attempts)
        off_table = np.eye(4)
        off_table[:3, 3] = [1.5, 0.0, C.TABLE_TOP_Z + 0.1]
        with pytest.raises(
            ObjectSettleError,
            match=r"did not come to rest on the table .* after 1 placement\(s\): it left the table",
        ):
            env.reset(seed=0, options={"object": "005_tomato_soup_can", "pose": off_table})
    finally:
        env.close()


#: A heuristic precision plan on 001 chips can lying on its side (the `paper` benchmark's pose 0
#: of that object): the first IK solution of its pre-grasp puts arm link 4 on the table.
_ARM_BLOCKED_SEED = 5647595470336639461
_ARM_BLOCKED_ACTION = {
    "grasp_type": 0,
    "palm_pose": np.array([0.642961, 0.034769, 0.670000, 0.354137, 0.336888, 0.631806, 0.601593]),
    "preshape": np.array(
        [0.075547, 0.235479, 0.008104, -0.049751, -0.132180, 0.219657, 1.396, 0.754693]
    ),
}


def test_an_arm_only_collision_at_the_pre_grasp_takes_another_arm_configuration(
    ycb_root: Path,
) -> None:
    # As a collision-free motion planner would, the executor tries the IK restarts for a
    # configuration whose arm clears the table; the same palm path follows.
    env = gym.make(
        "GraspType-v0",
        object_ids=["001_chips_can"],
        ycb_root=str(ycb_root),
        placement="resting",
        camera={"position": (1.3, 0.0, 1.55)},
    )
    try:
        env.reset(seed=_ARM_BLOCKED_SEED, options={"object": "001_chips_can"})
        scene = env.unwrapped._scene
        executor = scene.executor
        # the first IK solution of the pre-grasp puts the arm on the table...
        pose = _ARM_BLOCKED_ACTION["palm_pose"]
        axis = pose_to_matrix(pose)[:3, 0]
        pre = np.concatenate([pose[:3] - executor.config.backoff * axis, pose[3:]])
        first = executor.driver.plan([pre])
        assert first is not None
        probe = mujoco.MjData(scene.model)
        mujoco.mj_copyData(probe, scene.model, scene.data)
        hand = executor.hand_targets(_ARM_BLOCKED_ACTION["preshape"])
        executor.driver.teleport(probe, first[0])
        executor.set_hand(probe, hand, teleport=True)
        mujoco.mj_forward(scene.model, probe)
        blocked = executor.approach_violation(probe, executor.config.backoff)
        assert blocked is not None and blocked.part == "arm", blocked
        # ...and the trial goes past the pre-grasp with another arm configuration
        out = env.step(_ARM_BLOCKED_ACTION)[4]
        assert out["failure_reason"] != "pregrasp_collision", out
    finally:
        env.close()


def test_decomposition_parameters_per_object_reach_the_simulated_geometry(
    ycb_root: Path,
) -> None:
    import pickle

    quick = {"max_convex_hull": 2, "mcts_iterations": 5, "mcts_nodes": 4, "resolution": 200}
    env = gym.make(
        "GraspType-v0",
        object_ids=["005_tomato_soup_can", "builtin/mug"],
        ycb_root=str(ycb_root),
        coacd={"preprocess_resolution": 10},
        coacd_per_object={"005_tomato_soup_can": quick},
    )
    try:
        asset = env.unwrapped.object_asset("005_tomato_soup_can")
        assert 1 <= len(asset.hulls) <= 2
        params = asset.provenance["coacd_params"]
        assert params["max_convex_hull"] == 2 and params["preprocess_resolution"] == 10
        env.reset(seed=0, options={"object": "005_tomato_soup_can"})
        scene = env.unwrapped._scene
        body = scene.model.body(C.OBJECT_BODY).id
        hull_geoms = (scene.model.geom_bodyid == body) & (scene.model.geom_contype != 0)
        assert int(hull_geoms.sum()) == len(asset.hulls)
        again = pickle.loads(pickle.dumps(env.unwrapped))
        assert len(again.object_asset("005_tomato_soup_can").hulls) == len(asset.hulls)
        again.close()
    finally:
        env.close()
