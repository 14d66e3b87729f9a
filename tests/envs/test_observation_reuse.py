"""``reset(options={"reuse_observation": True})``: one render per seeded pose, the same bytes."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import grasp_type_bench  # noqa: F401  (registers the envs)
from grasp_type_bench.sim import camera


def test_a_reused_observation_is_the_render_of_the_same_reset(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    renders = []
    render = camera.DepthCamera.render

    def counted(self: Any, data: Any) -> Any:
        renders.append(1)
        return render(self, data)

    monkeypatch.setattr(camera.DepthCamera, "render", counted)
    env = gym.make(
        "GraspType-v0", object_ids=["builtin/mustard_bottle"], final_observation="initial"
    )
    fresh = gym.make("GraspType-v0", object_ids=["builtin/mustard_bottle"])
    try:
        options = {"object": "builtin/mustard_bottle", "reuse_observation": True}
        first, info = env.reset(seed=5, options=options)
        again, info_again = env.reset(seed=5, options=options)
        assert len(renders) == 1  # the second reset rendered nothing
        assert info_again == info  # and restored the same state
        reference, _ = fresh.reset(seed=5, options={"object": "builtin/mustard_bottle"})
        for key in reference:
            assert (
                np.array_equal(first[key], reference[key])
                and first[key].dtype == reference[key].dtype
            )
            assert np.array_equal(again[key], reference[key])
        again["depth"][0, 0] = -1.0  # the caller's copy: the kept one is unchanged
        third, _ = env.reset(seed=5, options=options)
        assert np.array_equal(third["depth"], reference["depth"])
        other, _ = env.reset(seed=6, options=options)  # another seed renders
        assert len(renders) == 3 and not np.array_equal(other["depth"], reference["depth"])
    finally:
        env.close()
        fresh.close()
