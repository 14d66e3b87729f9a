"""Scripted placements and actions from an env's true object pose, for tests, benchmarks and
demos (not planners: they read the object's ground-truth pose, which a planner never sees)."""

from __future__ import annotations

from typing import Any

import numpy as np

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.scripted import side_grasp_pose

__all__ = ["power_side_action", "upright_pose", "world_bounds"]


def upright_pose(
    env: Any, object_id: str, xy: tuple[float, float] = (0.6, 0.0), yaw: float = 0.0
) -> np.ndarray:
    """World pose standing the object on its mesh base (mesh z up) at ``xy`` [m], for
    ``reset(options={"object": object_id, "pose": ...})``."""
    asset = env.unwrapped.object_asset(object_id)
    pose = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    pose[:3, 3] = [xy[0], xy[1], C.TABLE_TOP_Z + 0.001 - float(asset.vertices[:, 2].min())]
    return pose


def world_bounds(env: Any, object_id: str, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned world bounds of the object's mesh at ``pose``."""
    verts = env.unwrapped.object_asset(object_id).vertices @ pose[:3, :3].T + pose[:3, 3]
    return verts.min(axis=0), verts.max(axis=0)


def power_side_action(
    env: Any, info: dict[str, Any], thumb_rotation: float = 0.9
) -> dict[str, Any]:
    """Scripted power side grasp (approach along +x) on the object of ``reset``'s ``info``."""
    lo, hi = world_bounds(env, info["object_id"], np.asarray(info["object_pose"]))
    centre = (lo + hi) / 2.0
    centre[2] = min(centre[2], C.TABLE_TOP_Z + 0.08)
    pose, preshape = side_grasp_pose(centre, radius=(hi - lo)[0] / 2.0, gap=0.01)
    preshape[6] = thumb_rotation
    return {"grasp_type": 1, "palm_pose": pose, "preshape": preshape}
