"""Analytic depth rendering for perception tests: exact ray casts of the floor, the table top and
oriented boxes, with a per-pixel label of what each ray hit (the known answer)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.constants import TABLE_CENTER_XY, TABLE_SIZE, TABLE_TOP_Z

#: The tests' camera: across the table from the robot, looking back along -x (the scene's
#: default camera stands beside the robot; these tests state their geometry for this one).
FAR_SIDE_CAMERA = CameraConfig(position=(1.3, 0.0, 1.55))

NOTHING, FLOOR, TABLE = 0, 1, 2  # box k is labelled 3 + k


@dataclass(frozen=True)
class Box:
    center: tuple[float, float, float]
    extents: tuple[float, float, float]
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def rotation(self) -> np.ndarray:
        return Rotation.from_euler("xyz", self.rpy_deg, degrees=True).as_matrix()


def resting_box(
    x: float, y: float, extents: tuple[float, float, float], yaw_deg: float = 0.0
) -> Box:
    """An upright box standing on the table top at (x, y), rotated by yaw about world z."""
    return Box((x, y, TABLE_TOP_Z + extents[2] / 2), extents, (0.0, 0.0, yaw_deg))


@dataclass(frozen=True)
class Render:
    depth: np.ndarray  # (H, W) float32 planar depth [m], 0 = no return
    labels: np.ndarray  # (H, W) int: NOTHING, FLOOR, TABLE or 3 + box index
    points: np.ndarray  # (H, W, 3) exact world hit points [m] (nan where nothing was hit)
    intrinsics: np.ndarray
    camera_pose: np.ndarray


def _hit_box(origin: np.ndarray, dirs: np.ndarray, box: Box) -> np.ndarray:
    """Ray parameter of the first hit on an oriented box (slab method), inf where missed."""
    rot = box.rotation
    o = (origin - np.asarray(box.center)) @ rot
    d = dirs @ rot
    half = np.asarray(box.extents) / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - o) / d
        t2 = (half - o) / d
    tmin = np.nanmax(np.minimum(t1, t2), axis=1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (tmax >= tmin) & (tmin > 0)
    return np.where(hit, tmin, np.inf)


def render(
    boxes: list[Box],
    camera: CameraConfig | None = None,
    *,
    table: bool = True,
    floor: bool = True,
) -> Render:
    """Ray-cast the scene through every pixel centre of ``camera`` (default: the scene camera).

    Hits outside the camera's range (Kinect v2: 0.5-4.5 m) read 0 and are labelled NOTHING.
    """
    cam = camera or FAR_SIDE_CAMERA
    k, pose = cam.intrinsics, cam.pose()
    v, u = np.mgrid[0 : cam.height, 0 : cam.width].astype(np.float64)
    rays_cam = np.stack([(u - k[0, 2]) / k[0, 0], (v - k[1, 2]) / k[1, 1], np.ones_like(u)], -1)
    rays_cam = rays_cam.reshape(-1, 3)
    dirs = rays_cam @ pose[:3, :3].T  # not normalised: t is then planar depth (z_cam = t)
    origin = pose[:3, 3]
    best = np.full(len(dirs), np.inf)
    labels = np.full(len(dirs), NOTHING)
    candidates: list[tuple[int, np.ndarray]] = []
    with np.errstate(divide="ignore", invalid="ignore"):
        if floor:
            t = -origin[2] / dirs[:, 2]
            candidates.append((FLOOR, np.where(t > 0, t, np.inf)))
        if table:
            t = (TABLE_TOP_Z - origin[2]) / dirs[:, 2]
            hit = origin + t[:, None] * dirs
            on = (np.abs(hit[:, 0] - TABLE_CENTER_XY[0]) <= TABLE_SIZE[0] / 2) & (
                np.abs(hit[:, 1] - TABLE_CENTER_XY[1]) <= TABLE_SIZE[1] / 2
            )
            candidates.append((TABLE, np.where(on & (t > 0), t, np.inf)))
    for index, box in enumerate(boxes):
        candidates.append((3 + index, _hit_box(origin, dirs, box)))
    for label, t in candidates:
        closer = t < best
        best[closer] = t[closer]
        labels[closer] = label
    finite = (best >= cam.min_range) & (best <= cam.max_range)
    labels[~finite] = NOTHING
    depth = np.where(finite, best, 0.0).astype(np.float32)
    points = np.where(finite[:, None], origin + best[:, None] * dirs, np.nan)
    shape = (cam.height, cam.width)
    return Render(depth.reshape(shape), labels.reshape(shape), points.reshape(*shape, 3), k, pose)


def box_surface_cloud(box: Box, spacing: float = 0.002) -> np.ndarray:
    """Points on a regular grid over all six faces of a box (symmetric: centroid = centre) [m]."""
    half = np.asarray(box.extents) / 2
    faces = []
    for axis in range(3):
        a, b = [i for i in range(3) if i != axis]
        ga = np.linspace(-half[a], half[a], max(2, round(2 * half[a] / spacing) + 1))
        gb = np.linspace(-half[b], half[b], max(2, round(2 * half[b] / spacing) + 1))
        ma, mb = np.meshgrid(ga, gb, indexing="ij")
        for sign in (-1.0, 1.0):
            face = np.zeros((ma.size, 3))
            face[:, a], face[:, b], face[:, axis] = ma.ravel(), mb.ravel(), sign * half[axis]
            faces.append(face)
    local = np.concatenate(faces)
    return local @ box.rotation.T + np.asarray(box.center)
