"""RGB frames for people: a free viewing camera, single frames and a recorder of whole trials.

The depth camera (``sim/camera.py``) is what planners see; this module renders what a person
wants to see: the arm, the hand and the object from a free camera (``mujoco.MjvCamera`` of type
``mjCAMERA_FREE``, placed by a look-at point, distance and angles), or from the depth camera's
viewpoint. :class:`TrialRecorder` is an observer for
:attr:`grasp_type_bench.sim.executor.GraspExecutor.observer`: it renders a frame whenever
``1 / fps`` of simulated time has passed, so a video played at ``fps`` runs in real time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from grasp_type_bench.configs import coerce_config
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.sim import constants as C

__all__ = ["DEPTH_VIEW", "FrameRenderer", "TrialRecorder", "ViewCamera", "view_camera"]

#: ``render_camera`` value that renders RGB from the depth camera's viewpoint and resolution.
DEPTH_VIEW = "depth_camera"


@dataclass(frozen=True)
class ViewCamera:
    """A free viewing camera (MuJoCo's orbiting camera), for RGB frames and videos.

    The default looks across the table from the robot's right-hand side (world -y), slightly
    from above, so the arm, the hand and the object are all in view through a whole trial.

    Attributes:
        lookat: Point the camera looks at, in the world [m].
        distance: Distance from the camera to ``lookat`` [m].
        azimuth: Direction of view about world z [deg]; 90 looks along world +y.
        elevation: Angle of the view above the horizontal [deg]; negative looks down.
        width: Frame width [px].
        height: Frame height [px].
        antialias: Render with the model's multisampling (4 samples): smoother edges at about 4x
            the frame time on a software renderer (measured 37 -> 170 ms per 640 x 480 frame on
            Mesa llvmpipe, loaded 2-core machine), so off by default.
    """

    lookat: tuple[float, float, float] = (0.5, 0.0, 0.85)
    distance: float = 1.7
    azimuth: float = 55.0
    elevation: float = -18.0
    width: int = 640
    height: int = 480
    antialias: bool = False

    def __post_init__(self) -> None:
        lookat = tuple(float(v) for v in self.lookat)
        if len(lookat) != 3 or not all(math.isfinite(v) for v in lookat):
            raise ConfigError(f"ViewCamera.lookat must be 3 finite numbers [m], got {lookat!r}")
        object.__setattr__(self, "lookat", lookat)
        if not (math.isfinite(self.distance) and self.distance > 0):
            raise ConfigError(f"ViewCamera.distance must be > 0 [m], got {self.distance!r}")
        for name in ("azimuth", "elevation"):
            if not math.isfinite(float(getattr(self, name))):
                raise ConfigError(f"ViewCamera.{name} must be finite [deg]")
        if not (16 <= int(self.width) <= 4096 and 16 <= int(self.height) <= 4096):
            raise ConfigError(
                f"ViewCamera resolution must be 16..4096 px per side, got "
                f"{self.width}x{self.height}"
            )

    def mjv_camera(self) -> mujoco.MjvCamera:
        """The equivalent ``mujoco.MjvCamera`` (free type)."""
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = self.lookat
        cam.distance = float(self.distance)
        cam.azimuth = float(self.azimuth)
        cam.elevation = float(self.elevation)
        return cam


def view_camera(value: ViewCamera | Mapping[str, Any] | str | None) -> ViewCamera | str:
    """The env's ``render_camera`` kwarg: None (the default :class:`ViewCamera`), a ViewCamera, a
    dict of its fields, or :data:`DEPTH_VIEW`."""
    if value == DEPTH_VIEW:
        return DEPTH_VIEW
    if isinstance(value, str):
        raise ConfigError(
            f"render_camera {value!r} unknown; valid: None (the free view camera), a dict of "
            f"ViewCamera fields, or {DEPTH_VIEW!r}"
        )
    return coerce_config(ViewCamera, value, "render_camera")


class FrameRenderer:
    """Renders RGB frames of one compiled scene. Owns a GL context: call :meth:`close`.

    Args:
        model: The scene (a model from :func:`grasp_type_bench.sim.scene.build_model`).
        view: The free camera, or :data:`DEPTH_VIEW` with ``depth_size`` = (height, width).
        depth_size: Resolution of the depth camera [px], used with :data:`DEPTH_VIEW`.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        view: ViewCamera | str,
        depth_size: tuple[int, int] = (424, 512),
    ) -> None:
        self.model = model
        antialias = False
        if isinstance(view, ViewCamera):
            height, width, antialias = view.height, view.width, view.antialias
            self._camera: mujoco.MjvCamera | str = view.mjv_camera()
        else:
            (height, width), self._camera = depth_size, C.CAMERA
        # The context reads the multisample count once, when it is made; the model keeps its own.
        quality = model.vis.quality
        samples = quality.offsamples
        if not antialias:
            quality.offsamples = 0
        try:
            self._renderer: mujoco.Renderer | None = mujoco.Renderer(model, height, width)
        finally:
            quality.offsamples = samples

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """(H, W, 3) uint8 frame of the current state (``mj_forward`` must have run)."""
        if self._renderer is None:
            raise RuntimeError("FrameRenderer was closed")
        self._renderer.update_scene(data, camera=self._camera)
        return np.asarray(self._renderer.render()).copy()

    def close(self) -> None:
        """Free the GL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class TrialRecorder:
    """Observer of a trial (``GraspExecutor.observer``) that keeps frames at a fixed rate.

    It renders the first call (the pre-grasp placement) and then one frame each time ``1 / fps``
    of simulated time has passed since the last one, so at most one frame per control period
    (50 frames/s at the default 20 ms); :meth:`finish` adds the final state. It only reads
    ``data``.

    Args:
        renderer: Renders each frame.
        fps: Frames per simulated second (> 0).

    Attributes:
        frames: The recorded (H, W, 3) uint8 frames, in order.
        phases: The trial phase of each frame (``"pre_grasp"``, ``"approach"``, ``"close"``,
            ``"lift"``, ``"hold"``; ``"end"`` for the final state of a trial that ended before the
            pre-grasp, e.g. unreachable).
        times: Simulated time of each frame since the first [s].
        qpos: The simulator's ``qpos`` at each frame (to replay the trial, e.g. in
            ``mujoco.viewer``).
    """

    def __init__(self, renderer: FrameRenderer, fps: float) -> None:
        if not (math.isfinite(fps) and fps > 0):
            raise ConfigError(f"recording rate must be > 0 frames/s, got {fps!r}")
        self.renderer = renderer
        self.period = 1.0 / float(fps)
        self.frames: list[np.ndarray] = []
        self.phases: list[str] = []
        self.times: list[float] = []
        self.qpos: list[np.ndarray] = []
        self._start: float | None = None
        self._next = 0.0

    def add(self, data: mujoco.MjData, phase: str) -> None:
        """Render and keep a frame of ``data`` now, whatever the rate."""
        if self._start is None:
            self._start = float(data.time)
        self.frames.append(self.renderer.render(data))
        self.phases.append(phase)
        self.times.append(float(data.time) - self._start)
        self.qpos.append(np.array(data.qpos))

    def finish(self, data: mujoco.MjData) -> None:
        """End the recording on the final state (after ``mj_forward``): a frame of it replaces
        the last one when that was taken at the same time, else it is added."""
        if self._start is not None and float(data.time) - self._start <= self.times[-1] + 1e-9:
            self.frames[-1] = self.renderer.render(data)
            self.qpos[-1] = np.array(data.qpos)
        else:
            self.add(data, self.phases[-1] if self.phases else "end")

    def __call__(self, data: mujoco.MjData, phase: str) -> None:
        t = 0.0 if self._start is None else float(data.time) - self._start
        if self._start is not None and t < self._next - 1e-9:
            return
        self.add(data, phase)
        while self._next <= t + 1e-9:  # on a fixed schedule: the mean rate is ``fps``
            self._next += self.period
