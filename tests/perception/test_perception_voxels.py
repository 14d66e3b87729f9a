"""The 20³ occupancy grid: known counts, index convention, table points kept."""

from __future__ import annotations

import numpy as np
import pytest
from perception_raycast import Box, box_surface_cloud
from scipy.spatial.transform import Rotation

from grasp_type_bench.perception import (
    ObjectFrame,
    PerceptionInputError,
    object_frame,
    voxel_centers,
    voxel_grid,
)

# Half-extents on voxel centres (odd multiples of 5 mm): the box covers 12 x 8 x 6 voxels.
BOX_EXTENTS = (0.11, 0.07, 0.05)
N_VOXELS = (12, 8, 6)


def _frame(seed: int) -> ObjectFrame:
    rng = np.random.default_rng(seed)
    return ObjectFrame(rng.uniform(-1, 1, 3), Rotation.random(random_state=rng).as_matrix())


def test_hollow_box_fills_its_shell_of_voxels() -> None:
    rpy = (30.0, -20.0, 75.0)
    box = Box((0.6, 0.1, 0.8), BOX_EXTENTS, rpy)
    cloud = box_surface_cloud(box, spacing=0.002)
    frame = object_frame(cloud, np.array([1.0, 0.0, 0.5]))
    grid = voxel_grid(cloud, frame)
    nx, ny, nz = N_VOXELS
    assert grid.shape == (20, 20, 20) and grid.dtype == bool
    assert grid.sum() == nx * ny * nz - (nx - 2) * (ny - 2) * (nz - 2)  # 336
    # The occupied block is centred in the grid: indices 4..15, 6..13, 7..12 along x, y, z.
    occupied = np.argwhere(grid)
    np.testing.assert_array_equal(occupied.min(axis=0), [4, 6, 7])
    np.testing.assert_array_equal(occupied.max(axis=0), [15, 13, 12])


def test_table_points_inside_the_grid_count() -> None:
    frame = _frame(0)
    local_box = box_surface_cloud(Box((0.0, 0.0, 0.0), BOX_EXTENTS))
    # A table plane at local z = -0.035 (a voxel-centre height below the box) covering the grid
    # and beyond: it adds one full 20 x 20 layer, the part outside the grid is ignored.
    g = np.arange(-0.2, 0.2, 0.004)
    gx, gy = np.meshgrid(g, g)
    table = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, -0.035)])
    grid = voxel_grid(frame.to_world(np.vstack([local_box, table])), frame)
    nx, ny, nz = N_VOXELS
    assert grid.sum() == nx * ny * nz - (nx - 2) * (ny - 2) * (nz - 2) + 20 * 20
    assert grid[:, :, 6].all()


def test_index_convention_and_grid_bounds() -> None:
    frame = _frame(1)
    local = np.array(
        [
            [0.003, -0.097, 0.0999],  # -> (10, 0, 19)
            [-0.1 + 1e-9, -0.1 + 1e-9, 0.1 - 1e-9],  # just inside two corners -> (0, 0, 19)
            [0.1 + 1e-9, 0.0, 0.0],  # just outside the upper x face
            [0.0, -0.1 - 1e-9, 0.0],  # just outside the lower y face
            [0.0, 0.25, 0.0],  # far outside
        ]
    )
    grid = voxel_grid(frame.to_world(local), frame)
    assert np.argwhere(grid).tolist() == [[0, 0, 19], [10, 0, 19]]
    centres = voxel_centers(frame)
    assert centres.shape == (20, 20, 20, 3)
    np.testing.assert_allclose(
        frame.to_object(centres[10, 0, 19]), [0.005, -0.095, 0.095], atol=1e-12
    )
    # Every voxel centre lands in its own voxel.
    assert voxel_grid(centres.reshape(-1, 3), frame).all()


def test_empty_cloud_and_other_sizes() -> None:
    frame = _frame(2)
    assert not voxel_grid(np.zeros((0, 3)), frame).any()
    coarse = voxel_grid(frame.to_world(np.array([[0.05, 0.05, 0.05]])), frame, dim=4, size=0.05)
    assert coarse.shape == (4, 4, 4) and np.argwhere(coarse).tolist() == [[3, 3, 3]]
    with pytest.raises(PerceptionInputError, match="voxel grid dim must be an integer >= 1, got 0"):
        voxel_grid(np.zeros((1, 3)), frame, dim=0)
    with pytest.raises(PerceptionInputError, match=r"voxel size must be > 0 \[m\], got -0.01"):
        voxel_grid(np.zeros((1, 3)), frame, size=-0.01)
