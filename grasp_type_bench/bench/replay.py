"""Re-run one benchmark trial with its protocol's seeds and record it (``grasp-type-bench show``,
the report's stills).

A trial is fixed by its protocol and cell (planner, requested type, object, pose, repeat): the
pose and planner seeds come from the protocol (:func:`cell_task`), and the trial runs through the
benchmark's own trial function (:func:`~grasp_type_bench.bench.trial.run_trial_in`) in an env
made with the protocol's settings plus rendering. Recording only reads the simulation, so the
record is the benchmark's (tested).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.runner import make_task, resolve_object_ids
from grasp_type_bench.errors import ConfigError

__all__ = ["TrialReplay", "cell_task", "replay_trial", "still_frame", "watch"]


@dataclass(frozen=True)
class TrialReplay:
    """A re-run trial and what was recorded of it.

    Attributes:
        record: The trial record (as the benchmark stores it).
        frames: (H, W, 3) uint8 frames: the trial at ``fps`` (pre-grasp to the final state),
            or one frame of the scene when nothing was executed (a failed plan).
        phases: The trial phase of each frame (``"reset"`` for a scene without a trial).
        qpos: The simulator state of each frame (for :func:`watch`).
        fps: Frames per simulated second.
        model: The compiled scene (for :func:`watch`).
    """

    record: dict[str, Any]
    frames: list[np.ndarray]
    phases: list[str]
    qpos: list[np.ndarray]
    fps: float
    model: mujoco.MjModel = field(repr=False)


def cell_task(
    protocol: BenchmarkProtocol,
    planner: str,
    object_id: str,
    pose_index: int,
    requested_type: str,
    trial_index: int = 0,
    planner_kwargs: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The benchmark task of one cell of ``protocol`` (its pose and planner seeds).

    Raises:
        ConfigError: The object, pose, type or repeat is not part of the protocol.
    """
    from grasp_type_bench.objects.catalog import suggest

    ids = resolve_object_ids(protocol)
    if object_id not in ids:
        raise ConfigError(
            f"object {object_id!r} is not in protocol {protocol.name!r}; valid: "
            f"{', '.join(ids)}.{suggest(object_id, ids)}"
        )
    if not 0 <= pose_index < protocol.poses_per_object:
        raise ConfigError(
            f"pose {pose_index} out of range: protocol {protocol.name!r} has poses "
            f"0..{protocol.poses_per_object - 1}"
        )
    if requested_type not in protocol.grasp_types:
        raise ConfigError(
            f"grasp type {requested_type!r} is not in protocol {protocol.name!r}; valid: "
            f"{', '.join(protocol.grasp_types)}"
        )
    if not 0 <= trial_index < protocol.trials_per_cell:
        raise ConfigError(
            f"trial {trial_index} out of range: protocol {protocol.name!r} has "
            f"{protocol.trials_per_cell} per cell"
        )
    return make_task(
        protocol, planner, requested_type, object_id, pose_index, trial_index, planner_kwargs
    )


def replay_trial(
    task: Mapping[str, Any], fps: float = 25.0, view: Mapping[str, Any] | None = None
) -> TrialReplay:
    """Run ``task`` (a :func:`cell_task` or a stored record's task) and record it.

    Args:
        task: The benchmark task.
        fps: Recorded frames per simulated second.
        view: :class:`~grasp_type_bench.envs.rendering.ViewCamera` fields (None: the default).
    """

    from grasp_type_bench.bench.trial import _get_planner, is_privileged, make_env, run_trial_in

    protocol = BenchmarkProtocol.from_dict(task["protocol"])
    planner, _identity = _get_planner(
        str(task["planner"]), task.get("planner_kwargs") or {}, task.get("planner_identity")
    )
    env = make_env(
        protocol,
        [str(task["object_id"])],
        privileged=is_privileged(planner),
        render_mode="rgb_array",
        render_fps=fps,
        render_camera=dict(view) if view is not None else None,
    )
    try:
        record = run_trial_in(env, task)
        unwrapped: Any = env.unwrapped
        recording = unwrapped.trial_recording
        if recording is not None:
            frames, phases, qpos = recording.frames, recording.phases, recording.qpos
        else:  # no plan was executed: show the scene the planner saw
            frames, phases = [env.render()], ["reset"]
            qpos = [np.array(unwrapped._scene.data.qpos)]
        model = unwrapped._scene.model
    finally:
        env.close()
    return TrialReplay(record, list(frames), list(phases), list(qpos), float(fps), model)


def still_frame(replay: TrialReplay) -> np.ndarray:
    """The frame that shows the trial best: the last of the lift when there was one (the object
    in the air, or left behind), else the last frame."""
    for phase in ("lift", "close"):
        if phase in replay.phases:
            return replay.frames[len(replay.phases) - 1 - replay.phases[::-1].index(phase)]
    return replay.frames[-1]


def watch(replay: TrialReplay, loops: int | None = None) -> None:
    """Play the recorded trial in ``mujoco.viewer`` (needs a display) until the window closes
    (or ``loops`` times), at real (simulated) time."""
    import mujoco.viewer

    data = mujoco.MjData(replay.model)
    played = 0
    with mujoco.viewer.launch_passive(replay.model, data) as viewer:
        while viewer.is_running() and (loops is None or played < loops):
            for qpos in replay.qpos:
                start = time.perf_counter()
                data.qpos[:] = qpos
                mujoco.mj_forward(replay.model, data)
                viewer.sync()
                time.sleep(max(0.0, 1.0 / replay.fps - (time.perf_counter() - start)))
                if not viewer.is_running():
                    break
            played += 1
