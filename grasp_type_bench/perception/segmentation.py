"""Object segmentation: workspace crop, RANSAC table plane, points above the plane.

Paper Sec. III-B: "segment the object from the 3D point cloud by fitting a plane to the table
using RANSAC and extracting the points above the table". The crop to a workspace box around the
table comes first: it keeps the floor, the table's sides and any robot points out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from grasp_type_bench._linalg import eigh3, matmul, norm
from grasp_type_bench.perception.config import PerceptionConfig
from grasp_type_bench.perception.errors import EmptySegmentationError, TablePlaneNotFoundError

__all__ = ["Segmentation", "crop_workspace", "fit_table_plane", "segment_object"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class Segmentation:
    """Result of :func:`segment_object`.

    Attributes:
        workspace_index: (M,) indices of the input points inside the workspace box.
        workspace_points: (M, 3) those points [m] (object and table; the voxel grid's input).
        object_index: (K,) indices of the input points above the table plane by more than
            ``min_height`` inside the workspace (a subset of ``workspace_index``).
        object_points: (K, 3) those points [m].
        table_plane: (4,) plane ``[a, b, c, d]``, unit normal pointing up,
            ``a x + b y + c z + d = 0``.
        table_inliers: RANSAC inliers of the final plane in the subsample.
    """

    workspace_index: NDArray[np.intp]
    workspace_points: FloatArray
    object_index: NDArray[np.intp]
    object_points: FloatArray
    table_plane: FloatArray
    table_inliers: int


def crop_workspace(
    points: FloatArray, low: tuple[float, float, float], high: tuple[float, float, float]
) -> BoolArray:
    """(N,) bool mask of the points inside the axis-aligned box ``[low, high]`` [m] (inclusive)."""
    mask = (points[:, 0] >= low[0]) & (points[:, 0] <= high[0])
    for axis in (1, 2):
        col = points[:, axis]
        mask &= (col >= low[axis]) & (col <= high[axis])
    return mask


#: Points that score each numpy RANSAC hypothesis (the refit uses the whole subsample).
_SCORE_POINTS = 1000


def _box_text(config: PerceptionConfig) -> str:
    low = ", ".join(f"{v:.3f}" for v in config.workspace_low)
    high = ", ".join(f"{v:.3f}" for v in config.workspace_high)
    return f"({low})...({high})"


def _plane_through(normal: FloatArray, point: FloatArray) -> FloatArray:
    return np.append(normal, -float(matmul(normal, point)))


def _refit(points: FloatArray) -> FloatArray:
    """Least-squares (orthogonal distance) plane through points, unit normal pointing up."""
    centre = points.mean(axis=0)
    centred = points - centre
    # the scatter's smallest eigenvector (the last right singular vector of the centred
    # points), BLAS-free so that the plane has the same bits on every CPU (_linalg)
    normal = eigh3(matmul(centred.T, centred))[1][:, 0]
    if normal[2] < 0:
        normal = -normal
    return _plane_through(normal, centre)


def _ransac_numpy(sample: FloatArray, config: PerceptionConfig) -> FloatArray | None:
    """Best near-horizontal plane hypothesis through 3 sampled points, all scored at once."""
    rng = np.random.default_rng(config.ransac_seed + 1)
    tri = rng.integers(0, len(sample), size=(config.ransac_iterations, 3))
    a, b, c = sample[tri[:, 0]], sample[tri[:, 1]], sample[tri[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12
    normals[ok] /= norms[ok, None]
    normals[normals[:, 2] < 0] *= -1.0
    ok &= normals[:, 2] >= math.cos(math.radians(config.max_table_tilt_deg))
    if not np.any(ok):
        return None
    normals, a = normals[ok], a[ok]
    offsets = -np.einsum("ij,ij->i", normals, a)
    # Score on the first _SCORE_POINTS of the (already random) sample: enough to rank the
    # hypotheses, and the cost no longer grows with the sample (the refit uses all of it).
    scored = sample[:_SCORE_POINTS]
    dist = np.abs(matmul(scored, normals.T) + offsets)
    counts = np.count_nonzero(dist < config.ransac_threshold, axis=0)
    best = int(np.argmax(counts))  # ties: the first hypothesis, so the result is deterministic
    return np.append(normals[best], offsets[best])


def _ransac_sklearn(sample: FloatArray, config: PerceptionConfig) -> FloatArray | None:
    """scikit-learn's RANSACRegressor on z = f(x, y) (the table is near-horizontal)."""
    from sklearn.linear_model import LinearRegression, RANSACRegressor

    model = RANSACRegressor(
        LinearRegression(),
        min_samples=3,
        residual_threshold=config.ransac_threshold,
        max_trials=config.ransac_iterations,
        random_state=config.ransac_seed,
    )
    try:
        model.fit(sample[:, :2], sample[:, 2])
    except ValueError:  # sklearn raises when no trial finds a valid consensus set
        return None
    cx, cy = model.estimator_.coef_
    normal = np.array([-cx, -cy, 1.0])
    scale = norm(normal)
    # z = cx x + cy y + c0  <=>  -cx x - cy y + z - c0 = 0
    return np.append(normal / scale, -float(model.estimator_.intercept_) / scale)


def fit_table_plane(points: FloatArray, config: PerceptionConfig) -> tuple[FloatArray, int]:
    """Fit the table plane to workspace points with seeded RANSAC on a subsample.

    The best hypothesis is refined twice by an orthogonal least-squares fit to its inliers.

    Args:
        points: (M, 3) world points inside the workspace [m].
        config: Subsample size, iterations, threshold, seed, tilt limit and backend.

    Returns:
        ``(plane, inliers)``: (4,) plane ``[a, b, c, d]`` with unit normal pointing up and the
        number of subsample points within ``ransac_threshold`` of it.

    Raises:
        TablePlaneNotFoundError: if there are too few points or no near-horizontal plane with
            at least ``min_table_inliers`` inliers.
    """
    n = len(points)
    if n < config.min_table_inliers:
        raise TablePlaneNotFoundError(
            f"found {n} points inside the workspace box {_box_text(config)} [m], need at least "
            f"{config.min_table_inliers} to fit the table plane: the camera may not see the table"
        )
    rng = np.random.default_rng(config.ransac_seed)
    # A random subsample (with replacement: cheaper than a permutation of every point), or all
    # points shuffled: the numpy backend scores on the first points of the sample, and the input
    # is in pixel order.
    if n > config.ransac_sample_size:
        sample = points[rng.integers(0, n, size=config.ransac_sample_size)]
    else:
        sample = points[rng.permutation(n)]
    if config.ransac_backend == "sklearn":
        plane = _ransac_sklearn(sample, config)
    else:
        plane = _ransac_numpy(sample, config)
    inliers = 0
    if plane is not None:
        # Two least-squares refinements on the inliers: the 3-point hypothesis is noisy.
        for _ in range(2):
            mask = np.abs(matmul(sample, plane[:3]) + plane[3]) < config.ransac_threshold
            if np.count_nonzero(mask) < 3:
                break
            plane = _refit(sample[mask])
        dist = np.abs(matmul(sample, plane[:3]) + plane[3])
        inliers = int(np.count_nonzero(dist < config.ransac_threshold))
    tilt = math.degrees(math.acos(min(1.0, plane[2]))) if plane is not None else float("nan")
    if plane is None or inliers < config.min_table_inliers or not tilt <= config.max_table_tilt_deg:
        raise TablePlaneNotFoundError(
            f"no plane within {config.max_table_tilt_deg} deg of world up has at least "
            f"{config.min_table_inliers} inliers (best: {inliers} of {len(sample)} sampled "
            f"workspace points, tilt {tilt:.1f} deg): the camera may not see the table"
        )
    return plane, inliers


def segment_object(points: FloatArray, config: PerceptionConfig) -> Segmentation:
    """Segment the object: crop to the workspace, fit the table, keep points above it.

    Args:
        points: (N, 3) world-frame cloud [m] (e.g. from :func:`backproject`).
        config: Workspace box, RANSAC settings, ``min_height`` and ``min_object_points``.

    Returns:
        The workspace and object points (with their indices into ``points``) and the table plane.

    Raises:
        TablePlaneNotFoundError: if the table plane cannot be fitted.
        EmptySegmentationError: if fewer than ``min_object_points`` points are above the table.
    """
    workspace = crop_workspace(points, config.workspace_low, config.workspace_high)
    inside = np.flatnonzero(workspace)
    ws_points = points[inside]
    plane, inliers = fit_table_plane(ws_points, config)
    above = matmul(ws_points, plane[:3]) + plane[3] > config.min_height
    n_obj = int(np.count_nonzero(above))
    if n_obj < config.min_object_points:
        raise EmptySegmentationError(
            f"segmented {n_obj} object points (more than {config.min_height} m above the table "
            f"inside the workspace box {_box_text(config)} [m]), "
            f"need at least {config.min_object_points}: the object may be out of view, "
            "occluded or off the table"
        )
    return Segmentation(inside, ws_points, inside[above], ws_points[above], plane, inliers)
