"""Depth-camera settings (Kinect v2 depth stream, docs/method.md §3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasp_type_bench._linalg import norm
from grasp_type_bench.errors import ConfigError

__all__ = ["CameraConfig"]


@dataclass(frozen=True)
class CameraConfig:
    """A pinhole depth camera placed by position and look-at target.

    Attributes:
        position: Camera centre in the world [m]. Default: beside the robot, about 90° from
            its approach direction, looking along the table's width (the authors' setup:
            their box-face pruning implies it; docs/robot.md).
        target: Point the optical axis passes through [m].
        width: Image width [px] (Kinect v2 depth: 512).
        height: Image height [px] (Kinect v2 depth: 424).
        focal_px: Focal length fx = fy [px] (Kinect v2: about 365.5, vertical FOV about 60 deg).
        min_range: Nearest valid depth [m] (Kinect v2: 0.5); nearer returns read 0.
        max_range: Farthest valid depth [m] (Kinect v2: 4.5); farther returns read 0.
    """

    position: tuple[float, float, float] = (0.65, -1.1, 1.35)
    target: tuple[float, float, float] = (0.65, 0.0, 0.62)
    width: int = 512
    height: int = 424
    focal_px: float = 365.5
    min_range: float = 0.5
    max_range: float = 4.5

    def __post_init__(self) -> None:
        for name in ("position", "target"):
            value = tuple(float(v) for v in getattr(self, name))
            if len(value) != 3 or not all(math.isfinite(v) for v in value):
                raise ConfigError(f"camera {name} must be 3 finite numbers [m], got {value!r}")
            object.__setattr__(self, name, value)
        if norm(np.subtract(self.target, self.position)) < 1e-6:
            raise ConfigError(f"camera target {self.target!r} equals its position")
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ConfigError(
                f"camera resolution must be 16..4096 px per side, got {self.width}x{self.height}"
            )
        if not self.focal_px > 0:
            raise ConfigError(f"focal_px must be > 0 [px], got {self.focal_px!r}")
        if not 0 < self.min_range < self.max_range:
            raise ConfigError(
                f"need 0 < min_range < max_range [m], got {self.min_range!r}, {self.max_range!r}"
            )

    @property
    def fovy_deg(self) -> float:
        """Vertical field of view [deg] implied by the focal length and image height."""
        return math.degrees(2.0 * math.atan(0.5 * self.height / self.focal_px))

    @property
    def intrinsics(self) -> np.ndarray:
        """(3, 3) pinhole matrix; pixel centres at integer (u = column, v = row) coordinates."""
        return np.array(
            [
                [self.focal_px, 0.0, (self.width - 1) / 2.0],
                [0.0, self.focal_px, (self.height - 1) / 2.0],
                [0.0, 0.0, 1.0],
            ]
        )

    def rotation(self) -> np.ndarray:
        """(3, 3) camera-to-world rotation, OpenCV optical convention (x right, y down, z fwd)."""
        forward = np.subtract(self.target, self.position)
        forward /= norm(forward)
        up = np.array([0.0, 0.0, 1.0])
        right = np.cross(forward, up)
        if norm(right) < 1e-6:  # looking straight down/up: pick world x as "up" in image
            right = np.cross(forward, np.array([1.0, 0.0, 0.0]))
        right /= norm(right)
        down = np.cross(forward, right)
        return np.stack([right, down, forward], axis=1)

    def pose(self) -> np.ndarray:
        """(4, 4) camera-to-world transform, OpenCV optical convention."""
        transform = np.eye(4)
        transform[:3, :3] = self.rotation()
        transform[:3, 3] = self.position
        return transform

    def mujoco_xyaxes(self) -> list[float]:
        """MuJoCo camera ``xyaxes`` (camera x right, y up; it looks along its -z)."""
        rot = self.rotation()
        return [*rot[:, 0].tolist(), *(-rot[:, 1]).tolist()]
