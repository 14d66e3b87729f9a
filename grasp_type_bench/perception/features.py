"""The visual pipeline's entry point: depth image → :class:`Features` (paper Sec. III-B).

Stages: back-projection (:mod:`.pointcloud`) → workspace crop, RANSAC table plane and points above
it (:mod:`.segmentation`) → principal-axis object frame and oriented box (:mod:`.frame`) →
20³ occupancy grid in that frame, table points included (:mod:`.voxels`) → PCA-15 (:mod:`.pca`);
plus an upright, table-aligned box for the heuristic planner (:mod:`.table_box`).

The pipeline is a deterministic function of its inputs (RANSAC is seeded by the config), and in a
benchmark every planner and grasp type of one object pose perceives the same depth image, so
:func:`extract_features` memoises its last :data:`MEMO_SIZE` results (without a PCA): a call whose
config, intrinsics, camera pose and depth image equal a kept call's (compared exactly, element by
element) gets a fresh copy of that result.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from grasp_type_bench.perception.config import PerceptionConfig
from grasp_type_bench.perception.errors import PerceptionInputError
from grasp_type_bench.perception.frame import ObjectFrame, OrientedBox, object_frame, oriented_box
from grasp_type_bench.perception.pca import VoxelPCA
from grasp_type_bench.perception.pointcloud import backproject
from grasp_type_bench.perception.segmentation import segment_object
from grasp_type_bench.perception.table_box import table_aligned_box
from grasp_type_bench.perception.voxels import voxel_grid

__all__ = ["Features", "extract_features"]

_DEFAULT_CONFIG = PerceptionConfig()
#: Results kept by the memo of :func:`extract_features`.
MEMO_SIZE = 4
#: (config, depth, intrinsics, camera pose, result), most recent last.
_MEMO: list[tuple[PerceptionConfig, np.ndarray, np.ndarray, np.ndarray, Features]] = []


@dataclass(frozen=True, eq=False)
class Features:
    """Everything the planners see of one depth image.

    Attributes:
        points: (N, 3) float64 segmented object points, world frame [m].
        pixels: (N,) flat row-major pixel index (``v * W + u``) of each object point.
        table_plane: (4,) plane ``[a, b, c, d]``, unit normal pointing up,
            ``a x + b y + c z + d = 0`` [m].
        frame: Object frame (centroid origin, principal axes; sign convention in :mod:`.frame`).
        box: Oriented bounding box of ``points`` along the frame's axes (the paper's frame).
        table_box: Upright box of ``points`` on the table plane (z = table normal, footprint =
            minimum-area rectangle, bottom on the table); see :mod:`.table_box`.
        grid: (20, 20, 20) bool occupancy, 1 cm voxels centred at ``frame.origin``, aligned with
            the frame; workspace points (object and table) inside it count.
        features: (15,) float64 PCA features, or ``None`` when no PCA was given.
    """

    points: NDArray[np.float64]
    pixels: NDArray[np.intp]
    table_plane: NDArray[np.float64]
    frame: ObjectFrame
    box: OrientedBox
    table_box: OrientedBox
    grid: NDArray[np.bool_]
    features: NDArray[np.float64] | None


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and bool(np.array_equal(a, b))


def _fresh(value: Any) -> Any:
    """A copy of a result: new arrays, new (frozen) dataclasses; cheaper than ``deepcopy``."""
    if isinstance(value, np.ndarray):
        return value.copy()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {f.name: _fresh(getattr(value, f.name)) for f in dataclasses.fields(value)}
        return dataclasses.replace(value, **fields)
    return value


def _memoised(
    depth: np.ndarray, intrinsics: np.ndarray, camera_pose: np.ndarray, config: PerceptionConfig
) -> Features:
    arrays = tuple(np.asarray(a) for a in (depth, intrinsics, camera_pose))
    if not all(a.dtype.kind in "fiub" for a in arrays):  # let the pipeline say what is wrong
        return _extract(depth, intrinsics, camera_pose, None, config)
    for k, (cfg, d, i, p, result) in enumerate(_MEMO):
        if cfg == config and _same(i, arrays[1]) and _same(p, arrays[2]) and _same(d, arrays[0]):
            _MEMO.append(_MEMO.pop(k))
            return _fresh(result)
    result = _extract(depth, intrinsics, camera_pose, None, config)
    _MEMO.append((config, *(a.copy() for a in arrays), result))  # type: ignore[arg-type]
    del _MEMO[:-MEMO_SIZE]
    return _fresh(result)


def extract_features(
    depth: np.ndarray,
    intrinsics: np.ndarray,
    camera_pose: np.ndarray,
    pca: VoxelPCA | None = None,
    config: PerceptionConfig = _DEFAULT_CONFIG,
) -> Features:
    """Run the visual pipeline on one depth image.

    Args:
        depth: (H, W) float depth [m], planar along the optical axis; 0 or non-finite = invalid.
        intrinsics: (3, 3) pinhole matrix K [px].
        camera_pose: (4, 4) camera-to-world transform, OpenCV optical axes [m].
        pca: A fitted :class:`VoxelPCA` for the 15-D features, or ``None`` to skip them.
        config: Workspace box, RANSAC and grid settings.

    Returns:
        The segmented cloud, table plane, object frame, box, grid and (given ``pca``) features.

    Raises:
        PerceptionInputError: if an input array is malformed or ``pca`` expects another grid.
        TablePlaneNotFoundError: if no table plane is found in the workspace.
        EmptySegmentationError: if too few points lie above the table (object out of view or
            occluded).
    """
    if pca is None:
        return _memoised(depth, intrinsics, camera_pose, config)
    return _extract(depth, intrinsics, camera_pose, pca, config)


def _extract(
    depth: np.ndarray,
    intrinsics: np.ndarray,
    camera_pose: np.ndarray,
    pca: VoxelPCA | None,
    config: PerceptionConfig,
) -> Features:
    grid_shape = (config.grid_dim,) * 3
    if pca is not None and pca.grid_shape != grid_shape:
        raise PerceptionInputError(
            f"the PCA was fitted on grids of shape {pca.grid_shape}, this config makes {grid_shape}"
        )
    cloud, pixels = backproject(depth, intrinsics, camera_pose)
    seg = segment_object(cloud, config)
    points = seg.object_points
    toward = np.asarray(camera_pose, dtype=np.float64)[:3, 3] - points.mean(axis=0)
    frame = object_frame(points, toward)
    box = oriented_box(points, frame)
    grid = voxel_grid(seg.workspace_points, frame, config.grid_dim, config.voxel_size)
    feats = pca.transform(grid) if pca is not None else None
    return Features(
        points=points,
        pixels=pixels[seg.object_index],
        table_plane=seg.table_plane,
        frame=frame,
        box=box,
        table_box=table_aligned_box(points, seg.table_plane, toward),
        grid=grid,
        features=feats,
    )
