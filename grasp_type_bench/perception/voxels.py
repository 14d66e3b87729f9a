"""The paper's 20 × 20 × 20 occupancy grid (1 cm voxels) in the object frame (Sec. III-B).

Index convention: ``grid[i, j, k]`` is the voxel whose centre is at object-frame coordinates
``((i + 0.5) s - L / 2, (j + 0.5) s - L / 2, (k + 0.5) s - L / 2)`` with voxel size ``s`` and grid
side ``L = dim * s``: the grid is centred on the frame origin and aligned with its axes, ``i``
along object x. A point exactly on a shared face belongs to the voxel above it (floor rounding);
points on the grid's upper faces are outside.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from grasp_type_bench.perception.errors import PerceptionInputError
from grasp_type_bench.perception.frame import ObjectFrame

__all__ = ["voxel_centers", "voxel_grid"]


def _check(dim: int, size: float) -> None:
    if isinstance(dim, bool) or not isinstance(dim, int) or dim < 1:
        raise PerceptionInputError(f"voxel grid dim must be an integer >= 1, got {dim!r}")
    if not size > 0:
        raise PerceptionInputError(f"voxel size must be > 0 [m], got {size!r}")


def voxel_grid(
    points: np.ndarray, frame: ObjectFrame, dim: int = 20, size: float = 0.01
) -> NDArray[np.bool_]:
    """Occupancy of a ``dim³`` grid of ``size`` voxels centred on and aligned with ``frame``.

    Args:
        points: (N, 3) world points [m]: the object and whatever else is near it (the paper keeps
            the table points that fall inside the grid).
        frame: Object frame; the grid centre is its origin.
        dim: Voxels per side (paper: 20).
        size: Voxel side length [m] (paper: 0.01).

    Returns:
        (dim, dim, dim) bool occupancy, ``True`` where at least one point falls in the voxel.
    """
    _check(dim, size)
    grid = np.zeros((dim, dim, dim), dtype=bool)
    pts = np.asarray(points, dtype=np.float64)
    if pts.size == 0:
        return grid
    idx = np.floor(frame.to_object(pts) / size + dim / 2)
    inside = np.all((idx >= 0) & (idx < dim), axis=1)
    ijk = idx[inside].astype(np.intp)
    grid[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = True
    return grid


def voxel_centers(frame: ObjectFrame, dim: int = 20, size: float = 0.01) -> NDArray[np.float64]:
    """(dim, dim, dim, 3) world positions of the voxel centres [m] (same indexing as the grid)."""
    _check(dim, size)
    axis = (np.arange(dim) + 0.5) * size - dim * size / 2
    local = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1)
    return frame.to_world(local)
