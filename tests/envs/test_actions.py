"""Action parsing (parse only, no simulation): every bad input is an InvalidActionError naming
the field, the caller's arrays are never written, and ``grasp_type`` follows the space's rule."""

from __future__ import annotations

import copy
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from env_helpers import FAST_OBJECTS, power_side_action, upright_pose

from grasp_type_bench.envs.actions import action_space, parse_action
from grasp_type_bench.errors import InvalidActionError
from grasp_type_bench.grasp_types import GraspType

POSE = [0.5, 0.0, 0.8, 1.0, 0.0, 0.0, 0.0]
PRESHAPE = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]


def _action(**fields: Any) -> dict[str, Any]:
    action: dict[str, Any] = {"grasp_type": 1, "palm_pose": list(POSE), "preshape": list(PRESHAPE)}
    action.update(fields)
    return action


# ----------------------------------------------------------------------------- F3 quaternion
@pytest.mark.parametrize("scale", [1e154, 1.3e154, 1e200, 1e300, 1.7e308, 1e-5, 2.0])
def test_quaternions_of_any_finite_size_normalise_to_the_same_rotation(scale: float) -> None:
    quat = np.array([0.5, -0.5, 0.5, 0.5]) * 0.9
    pose = np.concatenate([[0.5, 0.0, 0.8], quat * scale])
    parsed = parse_action(_action(palm_pose=pose))
    np.testing.assert_allclose(parsed.palm_pose[3:], [0.5, -0.5, 0.5, 0.5], rtol=0, atol=1e-15)
    assert np.linalg.norm(parsed.palm_pose[3:]) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize(
    "quat", [[0, 0, 0, 0], [1e-7, 0, 0, 0], [0.0, -0.0, 0.0, 0.0], [1e-320, 0, 0, 1e-320]]
)
def test_zero_and_tiny_quaternions_are_refused(quat: list[float]) -> None:
    with pytest.raises(InvalidActionError, match=r"action\['palm_pose'\] quaternion .* zero norm"):
        parse_action(_action(palm_pose=[0.5, 0.0, 0.8, *quat]))


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_infinite_quaternions_are_refused(bad: float) -> None:
    with pytest.raises(InvalidActionError, match=r"action\['palm_pose'\] has non-finite values"):
        parse_action(_action(palm_pose=[0.5, 0.0, 0.8, bad, 0, 0, 0]))


# ----------------------------------------------------------------------------- F1/F2 grasp_type
ACCEPTED_TYPES: list[Any] = [
    0,
    1,
    GraspType.POWER,
    np.int64(1),
    np.int8(0),
    np.uint8(1),
    np.array(1),
    np.array(0, dtype=np.int32),
    True,  # a Python bool is an int, and Discrete.contains accepts it
]
REFUSED_TYPES: list[Any] = [
    np.inf,
    -np.inf,
    np.nan,
    np.float64(np.inf),
    1e300,
    0.7,
    1.9999,
    -0.9,
    1.0,
    np.float64(1.0),
    np.array(1.0),
    "1",
    b"1",
    "power",
    None,
    [1],
    np.array([1]),
    np.uint64(1),  # not castable to the space's int64
    np.bool_(True),
    1 + 0j,
    2,
    -1,
    2**70,
]


@pytest.mark.parametrize("value", ACCEPTED_TYPES, ids=repr)
def test_grasp_types_the_space_contains_are_accepted(value: Any) -> None:
    assert action_space()["grasp_type"].contains(value)
    assert parse_action(_action(grasp_type=value)).grasp_type == GraspType(int(value))


@pytest.mark.parametrize("value", REFUSED_TYPES, ids=repr)
def test_grasp_types_the_space_refuses_are_refused(value: Any) -> None:
    assert not action_space()["grasp_type"].contains(value)
    with pytest.raises(InvalidActionError, match=r"action\['grasp_type'\] = .* is invalid; valid"):
        parse_action(_action(grasp_type=value))


def test_grasp_type_message_names_the_value_and_its_type() -> None:
    with pytest.raises(InvalidActionError) as err:
        parse_action(_action(grasp_type=0.7))
    assert str(err.value) == (
        "action['grasp_type'] = 0.7 (float) is invalid; valid: 0 (precision), 1 (power) "
        "(an int or a 0-d numpy integer)"
    )


# ----------------------------------------------------------------------------- F4 no mutation
def test_parse_never_writes_the_callers_arrays() -> None:
    pose = np.array([0.5, 0.0, 0.8, 2.0, 0.0, 0.0, 0.0])
    preshape = np.array(PRESHAPE) + np.array([0.0] * 7 + [1e-10])  # clipped in the copy only
    before = (pose.copy(), preshape.copy())
    parsed = parse_action(_action(palm_pose=pose, preshape=preshape))
    assert np.array_equal(pose, before[0]) and np.array_equal(preshape, before[1])
    assert parsed.palm_pose[3] == 1.0
    assert not np.shares_memory(parsed.palm_pose, pose)
    assert not parsed.palm_pose.flags.writeable and not parsed.preshape.flags.writeable


# ----------------------------------------------------------------------------- F5 dtypes, keys
@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        (
            "palm_pose",
            np.array(POSE, dtype=complex) + 1j,
            r"action\['palm_pose'\] has dtype complex128 \(complex\); valid: 7 real numbers",
        ),
        ("palm_pose", [0.5, 0, 0.8, 1 + 0j, 0, 0, 0], r"dtype complex128 \(complex\)"),
        ("preshape", np.zeros(8, dtype=bool), r"action\['preshape'\] has dtype bool \(bool\)"),
        ("preshape", [False] * 8, r"action\['preshape'\] has dtype bool"),
        ("palm_pose", np.array(POSE, dtype=object), r"has dtype object \(object\)"),
        ("palm_pose", [str(v) for v in POSE], r"has dtype <U3 \(string\)"),
        ("palm_pose", [0.5, 0.0, [0.8], 1, 0, 0, 0], r"action\['palm_pose'\] is not numeric"),
        (
            "preshape",
            np.ma.masked_array(PRESHAPE, mask=[True] + [False] * 7),
            r"action\['preshape'\] is a masked array; pass a plain array of 8 real numbers",
        ),
        ("preshape", np.ma.masked_array(PRESHAPE), r"is a masked array"),
        ("palm_pose", None, r"action\['palm_pose'\] has dtype object"),
        ("palm_pose", [0.5, 0, 0.8, 2**80, 0, 0, 0], r"has dtype object"),
    ],
)
def test_non_real_arrays_are_refused(field: str, value: Any, message: str) -> None:
    with pytest.raises(InvalidActionError, match=message):
        parse_action(_action(**{field: value}))


def test_unknown_keys_are_refused_with_a_suggestion() -> None:
    action = _action()
    action["palm_position"] = action.pop("palm_pose")
    with pytest.raises(InvalidActionError) as err:
        parse_action(action)
    assert str(err.value) == (
        "action has unknown key 'palm_position'; valid keys: grasp_type, palm_pose, preshape. "
        "Did you mean 'palm_pose'?"
    )
    with pytest.raises(InvalidActionError, match=r"unknown key 'extra'; valid keys"):
        parse_action(_action(extra=1))
    with pytest.raises(InvalidActionError, match=r"unknown key 3; valid keys"):
        parse_action({**_action(), 3: 1})
    with pytest.raises(InvalidActionError, match=r"action is missing 'grasp_type'"):
        parse_action({"palm_pose": POSE, "preshape": PRESHAPE})


def test_real_dtypes_and_sequences_are_accepted() -> None:
    for pose in (tuple(POSE), np.array(POSE, dtype=np.float32), np.array(POSE, dtype=np.float16)):
        parsed = parse_action(_action(palm_pose=pose))
        assert parsed.palm_pose.dtype == np.float64
    preshape = np.array([0, 0, 0, 0, 0, 0, 1, 0], dtype=np.int16)
    ints = parse_action(_action(preshape=preshape, palm_pose=[0, 0, 1, 1, 0, 0, 0]))
    assert ints.preshape.dtype == np.float64 and ints.palm_pose[3] == 1.0


# ----------------------------------------------------------------------------- fuzz
def _fuzz_value(rng: np.random.Generator, valid: np.ndarray) -> Any:
    """A random variant of ``valid`` (an array field): mostly near-valid, often hostile."""
    n = valid.size
    if rng.random() < 0.6:  # a valid value in one of the accepted forms
        return [valid.copy(), valid.tolist(), tuple(valid.tolist()), valid.astype(np.float32)][
            int(rng.integers(4))
        ]
    kind = int(rng.integers(14))
    if kind == 0:
        return valid.copy()
    if kind == 1:
        return valid.tolist()
    if kind == 2:  # wrong length
        return rng.normal(size=int(rng.integers(0, 12)))
    if kind == 3:  # non-finite injected
        out = valid.copy()
        out[rng.integers(n)] = rng.choice([np.inf, -np.inf, np.nan])
        return out
    if kind == 4:  # huge or tiny magnitudes
        return valid * 10.0 ** float(rng.integers(-320, 309))
    if kind == 5:
        return valid.astype(rng.choice([np.float32, np.float16, np.int32, np.uint8]))
    if kind == 6:
        return valid.astype(complex) + 1j * float(rng.integers(0, 2))
    if kind == 7:
        return valid.astype(bool)
    if kind == 8:
        return np.ma.masked_array(valid, mask=rng.random(n) < 0.3)
    if kind == 9:
        return np.array(valid.tolist(), dtype=object)
    if kind == 10:
        return rng.choice([None, "abc", b"x", 1.0, 3, {"a": 1}])
    if kind == 11:  # random values around the valid range
        return valid + rng.normal(scale=float(rng.choice([1e-12, 0.1, 3.0])), size=n)
    if kind == 12:
        return valid.reshape(1, n)
    return [str(v) for v in valid]


def _fuzz_grasp_type(rng: np.random.Generator) -> Any:
    pool: list[Any] = ACCEPTED_TYPES if rng.random() < 0.5 else REFUSED_TYPES
    pick = pool[int(rng.integers(len(pool)))]
    if isinstance(pick, np.ndarray):
        return pick.copy()
    if int(rng.integers(4)) == 0:
        return float(rng.normal(0.5, 2.0))
    return pick


def _fuzz_action(rng: np.random.Generator) -> dict[Any, Any]:
    valid_pose = np.array([*rng.uniform([-0.5, -0.5, 0.5], [0.5, 0.5, 1.0]), *rng.normal(size=4)])
    space = action_space()
    valid_pre = space["preshape"].low + rng.random(8) * (
        space["preshape"].high - space["preshape"].low
    )
    action: dict[Any, Any] = {
        "grasp_type": _fuzz_grasp_type(rng),
        "palm_pose": _fuzz_value(rng, valid_pose),
        "preshape": _fuzz_value(rng, valid_pre),
    }
    edit = int(rng.integers(12))
    if edit == 0:
        del action[rng.choice(list(action))]
    elif edit == 1:
        action[rng.choice(["palm_position", "grasptype", "extra", "preshapes"])] = 0
    return action


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ma.MaskedArray):
        return (
            isinstance(b, np.ma.MaskedArray)
            and np.array_equal(a.data, b.data, equal_nan=a.dtype.kind in "fc")
            and np.array_equal(np.ma.getmaskarray(a), np.ma.getmaskarray(b))
        )
    if isinstance(a, np.ndarray):
        return (
            isinstance(b, np.ndarray)
            and a.dtype == b.dtype
            and a.shape == b.shape
            and (a.dtype == object or np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
        )
    if isinstance(a, float) and np.isnan(a):
        return isinstance(b, float) and np.isnan(b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same, a, b))
    return type(a) is type(b) and bool(a == b)


@pytest.mark.parametrize("seed", range(3))
def test_fuzz_parse_agrees_with_the_space_and_never_mutates(seed: int) -> None:
    rng = np.random.default_rng(1000 + seed)
    space = action_space()
    outcomes = {"accepted": 0, "refused": 0}
    for _ in range(200):
        action = _fuzz_action(rng)
        snapshot = copy.deepcopy(action)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Box.contains warns when it casts a list
            contains = space.contains(action)
        keys_ok = set(action) == {"grasp_type", "palm_pose", "preshape"}
        try:
            parsed = parse_action(action)
        except InvalidActionError as exc:
            outcomes["refused"] += 1
            message = str(exc)
            parsed = None
        except Exception as exc:  # pragma: no cover - the failure this test is for
            pytest.fail(f"{type(exc).__name__} escaped parse_action({action!r}): {exc}")
        assert _same(action, snapshot), f"parse_action modified its input {snapshot!r}"
        if keys_ok:
            gt_ok = space["grasp_type"].contains(action["grasp_type"])
            gt_refused = parsed is None and message.startswith("action['grasp_type']")
            assert gt_ok != gt_refused, (action["grasp_type"], parsed is not None)
        if parsed is None:
            # stricter than the space only where documented: zero quaternions, bool and masked
            if contains:
                documented = ("zero norm", "dtype bool", "masked array", "(string)")
                assert any(d in message for d in documented), message
            continue
        outcomes["accepted"] += 1
        pose = parsed.palm_pose
        assert pose.shape == (7,) and np.isfinite(pose).all()
        assert np.linalg.norm(pose[3:]) == pytest.approx(1.0, abs=1e-12)
        assert space["preshape"].contains(parsed.preshape)
        assert not pose.flags.writeable
    assert outcomes["accepted"] > 20 and outcomes["refused"] > 100, outcomes


# ----------------------------------------------------------------------------- two sanity trials
def test_step_with_a_huge_quaternion_runs_the_same_trial_and_leaves_the_action_alone() -> None:
    env = gym.make("GraspType-v0", object_ids=FAST_OBJECTS[:1])
    try:
        infos = []
        for scale in (1.0, 1e200):  # 1e200 overflowed the norm to 0 (F3) in the first version
            _, info = env.reset(seed=3, options={"pose": upright_pose(env, FAST_OBJECTS[0])})
            action = power_side_action(env, info)
            action["palm_pose"] = np.asarray(action["palm_pose"], dtype=np.float64)
            action["palm_pose"][3:] *= scale
            sent = copy.deepcopy(action)
            *_, out = env.step(action)
            assert all(
                np.array_equal(action[k], sent[k]) for k in sent
            )  # F4: not normalised in place
            infos.append(out)
        assert infos[0] == infos[1]
    finally:
        env.close()
