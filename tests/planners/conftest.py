"""Fixtures of the planner tests: depth observations of a box on the table, by exact ray casting.

The camera stands across the table from the robot, looking back toward -x and down
(``FAR_SIDE_CAMERA``; the scene's default stands beside the robot, the face rules tested here
hold for any camera), so the synthetic observation has the env's conventions:
planar depth along the optical axis [m], 0 = no return, OpenCV optical camera-to-world pose.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.constants import TABLE_CENTER_XY, TABLE_SIZE, TABLE_TOP_Z

FAR_SIDE_CAMERA = CameraConfig(position=(1.3, 0.0, 1.55))

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

BoxObservation = Callable[..., dict[str, np.ndarray]]


def _ray_box(origin: np.ndarray, dirs: np.ndarray, center, rotation, extents) -> np.ndarray:
    """Ray parameter of the first hit of each ray with an oriented box (inf = miss)."""
    o = rotation.T @ (origin - center)
    d = dirs @ rotation  # (N, 3) directions in the box frame
    half = 0.5 * np.asarray(extents)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - o) / d
        t2 = (half - o) / d
    t1 = np.where(np.isnan(t1), -np.inf, t1)
    t2 = np.where(np.isnan(t2), np.inf, t2)
    t_near = np.max(np.minimum(t1, t2), axis=1)
    t_far = np.min(np.maximum(t1, t2), axis=1)
    hit = (t_far >= np.maximum(t_near, 0.0)) & (t_near > 0.0)
    return np.where(hit, t_near, np.inf)


def _ray_plane_z(origin: np.ndarray, dirs: np.ndarray, z: float) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (z - origin[2]) / dirs[:, 2]
    return np.where(t > 0, t, np.inf)


def render_box(
    center_xy: tuple[float, float],
    extents: tuple[float, float, float],
    yaw: float = 0.0,
    camera: CameraConfig | None = None,
) -> dict[str, np.ndarray]:
    """Depth observation of a box resting on the table (plus the floor around the table).

    Args:
        center_xy: Box centre on the table (x, y) [m].
        extents: Full box lengths along its own x, y, z [m] (z is vertical).
        yaw: Rotation of the box about world z [rad].
        camera: Depth camera; the scene default when None.

    Returns:
        ``{"depth": (H, W) float32 [m], "intrinsics": (3, 3), "camera_pose": (4, 4)}``.
    """
    cam = camera or FAR_SIDE_CAMERA
    k, pose = cam.intrinsics, cam.pose()
    u, v = np.meshgrid(np.arange(cam.width), np.arange(cam.height))
    rays_cam = np.stack(
        [(u - k[0, 2]) / k[0, 0], (v - k[1, 2]) / k[1, 1], np.ones_like(u, dtype=float)], axis=-1
    ).reshape(-1, 3)
    dirs = rays_cam @ pose[:3, :3].T  # camera z-component 1: t is the planar depth
    origin = pose[:3, 3]
    t_table = _ray_plane_z(origin, dirs, TABLE_TOP_Z)
    hit = origin + t_table[:, None] * dirs
    on_table = (np.abs(hit[:, 0] - TABLE_CENTER_XY[0]) <= TABLE_SIZE[0] / 2) & (
        np.abs(hit[:, 1] - TABLE_CENTER_XY[1]) <= TABLE_SIZE[1] / 2
    )
    t = np.minimum(np.where(on_table, t_table, np.inf), _ray_plane_z(origin, dirs, 0.0))
    rot = Rotation.from_euler("z", yaw).as_matrix()
    center = np.array([center_xy[0], center_xy[1], TABLE_TOP_Z + extents[2] / 2])
    t = np.minimum(t, _ray_box(origin, dirs, center, rot, extents))
    valid = np.isfinite(t) & (t >= cam.min_range) & (t <= cam.max_range)
    depth = np.where(valid, t, 0.0).reshape(cam.height, cam.width).astype(np.float32)
    return {"depth": depth, "intrinsics": k, "camera_pose": pose}


@pytest.fixture(scope="session")
def box_observation() -> BoxObservation:
    """Factory fixture: ``box_observation(center_xy, extents, yaw=0.0)`` -> observation dict."""
    return render_box


@pytest.fixture(scope="session")
def standard_observation() -> dict[str, np.ndarray]:
    """A 6 x 8 x 15 cm box (a small bottle-sized object) near the table centre, yawed 20°."""
    return render_box((0.75, 0.05), (0.06, 0.08, 0.15), yaw=np.deg2rad(20.0))
