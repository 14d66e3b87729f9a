"""Scripted grasps used by the demo command, the tests and the physics benchmarks."""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["palm_quat", "side_grasp_pose", "top_grasp_pose"]

#: Preshape of the scripted grasps: fingers slightly flexed, thumb opposed (rad, preshape order).
SCRIPTED_PRESHAPE = np.array([0.0, 0.3, 0.0, 0.3, 0.0, 0.3, 1.396, 0.6])


def palm_quat(approach: np.ndarray, thumb: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of a palm frame with +x = approach and +y = thumb direction."""
    x = np.asarray(approach, dtype=np.float64)
    x = x / np.linalg.norm(x)
    y = np.asarray(thumb, dtype=np.float64)
    y = y - x * np.dot(x, y)
    y = y / np.linalg.norm(y)
    z = np.cross(x, y)
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.stack([x, y, z], axis=1).flatten())
    return np.asarray(q / np.linalg.norm(q))


def side_grasp_pose(
    center: np.ndarray, radius: float, gap: float = 0.01
) -> tuple[np.ndarray, np.ndarray]:
    """Power side grasp from the robot's side (approach +x, thumb up) on an upright cylinder.

    The palm faces the cylinder ``gap`` [m] from its surface at the height of ``center``, shifted
    along the fingers so they wrap around it. Returns (palm pose (7,), preshape (8,)).
    """
    center = np.asarray(center, dtype=np.float64)
    quat = palm_quat(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    # palm +z (fingers) points to world -y: shift the palm to +y so the finger bases pass the axis
    pos = center + np.array([-(radius + gap), 0.045, 0.02])
    return np.concatenate([pos, quat]), SCRIPTED_PRESHAPE.copy()


def top_grasp_pose(
    center: np.ndarray, height: float, standoff: float
) -> tuple[np.ndarray, np.ndarray]:
    """Top-down grasp: palm ``standoff`` [m] above an object of ``height`` centred at ``center``."""
    center = np.asarray(center, dtype=np.float64)
    quat = palm_quat(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
    pos = center + np.array([0.0, 0.0, height / 2.0 + standoff])
    return np.concatenate([pos, quat]), SCRIPTED_PRESHAPE.copy()
