"""Depth image to world-frame point cloud (pinhole back-projection with cached rays).

Conventions (project-wide): ``depth`` is planar depth along the optical axis [m], 0 = invalid;
pixel ``(u, v)`` = (column, row) has its centre at integer coordinates; ``camera_pose`` is
camera-to-world in the OpenCV optical convention (x right, y down, z forward).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from grasp_type_bench._linalg import matmul
from grasp_type_bench.perception.errors import PerceptionInputError

__all__ = ["backproject", "camera_rays", "check_camera", "valid_depth_mask"]

FloatArray = NDArray[np.float64]


def check_camera(depth: np.ndarray, intrinsics: np.ndarray, camera_pose: np.ndarray) -> None:
    """Validate a depth image, its intrinsics and its camera pose.

    Args:
        depth: (H, W) float depth image [m].
        intrinsics: (3, 3) pinhole matrix K [px].
        camera_pose: (4, 4) camera-to-world transform [m].

    Raises:
        PerceptionInputError: naming the offending argument, its shape or value and what is valid.
    """
    if not isinstance(depth, np.ndarray) or depth.ndim != 2 or depth.size == 0:
        shape = getattr(depth, "shape", type(depth).__name__)
        raise PerceptionInputError(f"depth must be a non-empty (H, W) array [m], got {shape}")
    if not np.issubdtype(depth.dtype, np.floating):
        raise PerceptionInputError(f"depth must be a float array [m], got dtype {depth.dtype}")
    k = np.asarray(intrinsics, dtype=np.float64)
    if k.shape != (3, 3) or not np.all(np.isfinite(k)):
        raise PerceptionInputError(f"intrinsics must be a finite (3, 3) matrix, got {k.shape}")
    if k[0, 0] <= 0 or k[1, 1] <= 0 or np.any(k[2] != (0.0, 0.0, 1.0)) or k[1, 0] != 0:
        raise PerceptionInputError(
            "intrinsics must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0, "
            f"got {k.tolist()}"
        )
    t = np.asarray(camera_pose, dtype=np.float64)
    if t.shape != (4, 4) or not np.all(np.isfinite(t)):
        raise PerceptionInputError(f"camera_pose must be a finite (4, 4) matrix, got {t.shape}")
    r = t[:3, :3]
    if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
        raise PerceptionInputError(
            f"camera_pose[:3, :3] must be a rotation (orthonormal, det +1), got {r.tolist()}"
        )
    if np.any(t[3] != (0.0, 0.0, 0.0, 1.0)):
        raise PerceptionInputError(
            f"camera_pose's last row must be [0, 0, 0, 1], got {t[3].tolist()}"
        )


@lru_cache(maxsize=8)
def _rays(k_flat: tuple[float, ...], height: int, width: int) -> FloatArray:
    (fx, skew, cx), (_, fy, cy) = k_flat[0:3], k_flat[3:6]
    v, u = np.mgrid[0:height, 0:width].astype(np.float64)
    # K r = [u, v, 1] solved by back substitution (K is upper triangular, check_camera), not
    # with numpy.linalg.inv and a matrix product, whose BLAS kernel rounds differently on
    # another CPU (grasp_type_bench._linalg); the third component is exactly 1: depth is planar
    # along the optical axis
    ry = (v.ravel() - cy) / fy
    rx = (u.ravel() - cx - skew * ry) / fx
    rays = np.stack([rx, ry, np.ones(height * width)], axis=1)
    rays.setflags(write=False)
    return rays


def camera_rays(intrinsics: np.ndarray, shape: tuple[int, int]) -> FloatArray:
    """Camera-frame rays of every pixel, scaled so their z component is 1, cached per (K, shape).

    Args:
        intrinsics: (3, 3) pinhole matrix K [px].
        shape: Image shape ``(H, W)``.

    Returns:
        (H * W, 3) read-only float64 rays in row-major pixel order; ``ray * depth`` is the
        camera-frame point [m] of that pixel.
    """
    k = np.asarray(intrinsics, dtype=np.float64)
    return _rays(tuple(float(x) for x in k.ravel()), int(shape[0]), int(shape[1]))


@lru_cache(maxsize=8)
def _world_rays(
    k_flat: tuple[float, ...], height: int, width: int, rot_flat: tuple[float, ...]
) -> FloatArray:
    rot = np.array(rot_flat, dtype=np.float64).reshape(3, 3)
    rays = np.ascontiguousarray(matmul(rot, _rays(k_flat, height, width).T))  # (3, H*W): gathers
    rays.setflags(write=False)
    return rays


def valid_depth_mask(depth: np.ndarray) -> NDArray[np.bool_]:
    """(H, W) bool mask of pixels with a return: finite and > 0 (0 is the invalid marker)."""
    with np.errstate(invalid="ignore"):
        return np.isfinite(depth) & (depth > 0)


def backproject(
    depth: np.ndarray, intrinsics: np.ndarray, camera_pose: np.ndarray
) -> tuple[FloatArray, NDArray[np.intp]]:
    """Back-project a depth image to world-frame points, dropping invalid pixels.

    Args:
        depth: (H, W) float depth image [m], planar along the optical axis; 0 or non-finite
            values are invalid and dropped.
        intrinsics: (3, 3) pinhole matrix K [px].
        camera_pose: (4, 4) camera-to-world transform (OpenCV optical axes) [m].

    Returns:
        ``(points, pixels)``: (N, 3) float64 world points [m] (a Fortran-ordered view: each
        coordinate is contiguous) and (N,) flat row-major pixel indices (``v * W + u``) they
        came from, in increasing pixel order.

    Raises:
        PerceptionInputError: if an argument has the wrong shape or is not finite.
    """
    check_camera(depth, intrinsics, camera_pose)
    pixels = np.flatnonzero(valid_depth_mask(depth))
    z = depth.ravel()[pixels].astype(np.float64)
    pose = np.asarray(camera_pose, dtype=np.float64)
    # The rays are also cached rotated into the world, laid out (3, H*W): np.take of the valid
    # columns, a broadcast multiply by z and a translation are then all contiguous passes
    # (about 6x faster than gathering (N, 3) rows and a matrix product; docs/perception.md).
    k_flat = tuple(float(x) for x in np.asarray(intrinsics, dtype=np.float64).ravel())
    rot_flat = tuple(float(x) for x in pose[:3, :3].ravel())
    rays = _world_rays(k_flat, depth.shape[0], depth.shape[1], rot_flat)
    cols = np.take(rays, pixels, axis=1)
    cols *= z
    cols += pose[:3, 3, None]
    return cols.T, pixels
