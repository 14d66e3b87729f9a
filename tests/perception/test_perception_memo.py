"""Perception's memo: the same depth image is perceived once, every call gets its own result."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from grasp_type_bench.perception import PerceptionConfig, extract_features
from grasp_type_bench.perception import features as F


def _arrays(value: Any) -> list[np.ndarray]:
    if isinstance(value, np.ndarray):
        return [value]
    if dataclasses.is_dataclass(value):
        return [a for f in dataclasses.fields(value) for a in _arrays(getattr(value, f.name))]
    return []


@pytest.fixture
def observation() -> dict[str, np.ndarray]:
    import gymnasium as gym

    import grasp_type_bench  # noqa: F401

    env = gym.make("GraspType-v0", object_ids=["builtin/mustard_bottle"])
    try:
        obs, _ = env.reset(seed=3)
    finally:
        env.close()
    return obs


def test_memo_returns_equal_independent_results_and_misses_on_change(
    observation: dict[str, np.ndarray], monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = []
    real = F._extract
    monkeypatch.setattr(F, "_extract", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(F, "_MEMO", [])
    depth, K, pose = observation["depth"], observation["intrinsics"], observation["camera_pose"]
    first = extract_features(depth, K, pose)
    second = extract_features(depth.copy(), K.copy(), pose.copy())  # equal values, new arrays
    assert len(calls) == 1
    for a, b in zip(_arrays(first), _arrays(second), strict=True):
        assert np.array_equal(a, b) and a is not b  # equal, but never shared
    second.points[:] = 0.0  # a caller editing its result does not reach the next one
    assert np.array_equal(extract_features(depth, K, pose).points, first.points)
    changed = depth.copy()
    changed[changed > 0] += np.float32(0.001)  # the object 1 mm further: perceived again
    extract_features(changed, K, pose)
    extract_features(depth, K, pose, config=PerceptionConfig(ransac_seed=1))  # another config
    assert len(calls) == 3
