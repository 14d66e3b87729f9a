"""Trial recording: ``rgb_array`` keeps the whole trial's frames, ``rgb_array_list`` returns them
from ``render()``, at the chosen rate, and recording does not change the outcome."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from env_helpers import FAST_OBJECTS, power_side_action, upright_pose

SMALL_VIEW = {"width": 96, "height": 72}  # small frames keep the test fast


def _trial(render_mode: str | None, fps: float = 10.0) -> tuple[gym.Env, dict]:
    env = gym.make(
        "GraspTypeFloating-v0",
        object_ids=FAST_OBJECTS[:1],
        render_mode=render_mode,
        render_fps=fps,
        render_camera=SMALL_VIEW,
        final_observation="initial",
    )
    obj = FAST_OBJECTS[0]
    _obs, info = env.reset(seed=3, options={"object": obj, "pose": upright_pose(env, obj)})
    _obs, _reward, _term, _trunc, out = env.step(power_side_action(env, info))
    return env, out


def test_rgb_array_list_returns_the_whole_trial_at_the_chosen_rate() -> None:
    env, out = _trial("rgb_array_list", fps=10.0)
    try:
        assert out["lift_success"], out["failure_reason"]
        assert env.metadata["render_fps"] == 10.0
        frames = env.render()
        assert env.render() == []  # popped: the next call has nothing new
        # the settled scene after reset, then one frame per 0.1 s of the trial from the pre-grasp,
        # and the final state
        expected = 1 + 1 + int(out["sim_time"] / 0.1 + 1e-6) + 1
        assert expected - 1 <= len(frames) <= expected, (len(frames), expected)
        assert all(f.shape == (72, 96, 3) and f.dtype == np.uint8 for f in frames)
        phases = env.unwrapped.trial_frame_phases
        assert len(phases) == len(frames) - 1
        order = ["pre_grasp", "approach", "close", "lift", "hold"]
        assert [p for i, p in enumerate(phases) if i == 0 or phases[i - 1] != p] == order
        # the hand moves: the first and last frames of the trial and a mid-close one differ
        first, mid, last = frames[1], frames[1 + phases.index("close") + 3], frames[-1]
        for a, b in ((first, mid), (mid, last), (first, last)):
            assert np.abs(a.astype(int) - b.astype(int)).mean() > 0.5
    finally:
        env.close()


def test_rgb_array_keeps_the_trial_frames_and_render_returns_one_frame() -> None:
    env, out = _trial("rgb_array", fps=5.0)
    try:
        frame = env.render()
        assert isinstance(frame, np.ndarray) and frame.shape == (72, 96, 3)
        frames = env.unwrapped.trial_frames
        expected = 1 + int(out["sim_time"] / 0.2 + 1e-6) + 1
        assert expected - 1 <= len(frames) <= expected, (len(frames), expected)
        assert np.array_equal(frames[-1], frame)  # the last one is the end state
    finally:
        env.close()


def test_recording_does_not_change_the_outcome() -> None:
    recorded, out_recorded = _trial("rgb_array_list", fps=50.0)
    plain, out_plain = _trial(None)
    try:
        assert out_recorded == out_plain
        # 50 frames/s = one per 20 ms control period: every observer call
        per_period = round(0.02 / plain.unwrapped.physics.timestep)
        assert len(recorded.unwrapped.trial_frames) == 1 + out_plain["steps"] // per_period
    finally:
        recorded.close()
        plain.close()
