"""Per-object compiled scenes, built once and reused across resets (never inside a trial)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco

from grasp_type_bench.sim.camera import DepthCamera
from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.executor import GraspExecutor, TrialConfig
from grasp_type_bench.sim.physics import PhysicsProtocol
from grasp_type_bench.sim.scene import build_model

__all__ = ["CompiledScene", "SceneCache"]


@dataclass
class CompiledScene:
    """Everything the env needs for one object: model, data, executor, camera."""

    asset: Any
    model: mujoco.MjModel
    data: mujoco.MjData
    executor: GraspExecutor
    camera: DepthCamera

    def close(self) -> None:
        """Free the camera's GL context."""
        self.camera.close()


class SceneCache:
    """Compiles and keeps one :class:`CompiledScene` per object id.

    Args:
        arm: Arm variant (True) or floating hand (False).
        physics: Simulator settings.
        camera: Depth camera settings.
        trial: Trial timing and thresholds.
        max_size: Scenes kept alive (each holds a GL context); least recently used is dropped.
    """

    def __init__(
        self,
        arm: bool,
        physics: PhysicsProtocol,
        camera: CameraConfig,
        trial: TrialConfig,
        max_size: int = 16,
    ) -> None:
        self._arm, self._physics, self._camera, self._trial = arm, physics, camera, trial
        self._max_size = max_size
        self._scenes: dict[str, CompiledScene] = {}

    def get(self, object_id: str, asset: Any) -> CompiledScene:
        """The compiled scene of ``object_id`` (``asset`` is used only on first build)."""
        scene = self._scenes.pop(object_id, None)
        if scene is None:
            model = build_model(asset, arm=self._arm, physics=self._physics, camera=self._camera)
            scene = CompiledScene(
                asset=asset,
                model=model,
                data=mujoco.MjData(model),
                executor=GraspExecutor(model, arm=self._arm, config=self._trial),
                camera=DepthCamera(model, self._camera),
            )
            while len(self._scenes) >= self._max_size:
                oldest = next(iter(self._scenes))
                self._scenes.pop(oldest).close()
        self._scenes[object_id] = scene  # most recently used last
        return scene

    def close(self) -> None:
        """Free every scene."""
        for scene in self._scenes.values():
            scene.close()
        self._scenes.clear()
