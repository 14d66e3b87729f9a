"""A table-aligned bounding box: upright along the table normal, tight around the footprint.

The principal-axis box of :func:`~grasp_type_bench.perception.oriented_box` follows the paper's
object frame, and the PCA of a *visible* surface (top and front faces only) tilts that frame by a
few degrees for box-like objects (docs/perception.md). For the heuristic planner's faces
(docs/method.md §4) this box is often the better choice: its z axis is the table normal, its x/y
axes are the sides of the minimum-area rectangle around the points projected onto the table, and
it reaches down to the table (the segmentation drops the object's lowest ``min_height``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from grasp_type_bench._linalg import eigh3, matmul, norm
from grasp_type_bench.perception.errors import PerceptionInputError
from grasp_type_bench.perception.frame import OrientedBox

__all__ = ["table_aligned_box"]

FloatArray = NDArray[np.float64]


def _plane_basis(normal: FloatArray, toward: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors spanning the plane, the first along ``toward`` where it can be."""
    first = toward - matmul(toward, normal) * normal
    if norm(first) < 1e-9:
        helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
        first = helper - matmul(helper, normal) * normal
    first /= norm(first)
    return first, np.cross(normal, first)


def _min_area_rectangle(flat: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Minimum-area rectangle of 2-D points: (2,) unit side direction, (2,) low, (2,) high."""
    try:
        hull = flat[ConvexHull(flat).vertices]
    except (QhullError, ValueError):  # collinear or too few points: fall back to 2-D PCA
        centred = flat - flat.mean(axis=0)
        # the 2-D scatter padded to 3x3 for MuJoCo's BLAS-free eigen solver; its largest
        # eigenvector lies in the plane (the padded row and column are zero)
        direction = eigh3(np.pad(matmul(centred.T, centred), (0, 1)))[1][:2, 2]
        hull = flat
        dirs = direction[None]
    else:
        edges = np.roll(hull, -1, axis=0) - hull
        lengths = np.linalg.norm(edges, axis=1)
        dirs = edges[lengths > 1e-12] / lengths[lengths > 1e-12, None]
    normals = np.stack([-dirs[:, 1], dirs[:, 0]], axis=1)
    along, across = matmul(hull, dirs.T), matmul(hull, normals.T)
    area = np.ptp(along, axis=0) * np.ptp(across, axis=0)
    best = int(np.argmin(area))
    direction = dirs[best]
    side = np.array([along[:, best].min(), across[:, best].min()])
    top = np.array([along[:, best].max(), across[:, best].max()])
    return direction, side, top


def table_aligned_box(
    points: np.ndarray, table_plane: np.ndarray, toward: np.ndarray
) -> OrientedBox:
    """Upright bounding box of object points standing on a table plane.

    Args:
        points: (N, 3) segmented object points, world frame [m], N >= 1.
        table_plane: (4,) plane ``[a, b, c, d]`` with unit normal pointing up.
        toward: (3,) reference direction (e.g. toward the camera) that signs the x axis.

    Returns:
        A box with axis 2 = the table normal; axis 0 = the longer side of the minimum-area
        footprint rectangle, signed so that it has a non-negative component along ``toward``;
        axis 1 = axis 2 × axis 0. Extents are (long side, short side, height of the highest
        point above the plane); the box's bottom face lies on the plane.
    """
    pts = np.asarray(points, dtype=np.float64)
    plane = np.asarray(table_plane, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0:
        raise PerceptionInputError(f"table_aligned_box needs (N >= 1, 3) points, got {pts.shape}")
    if plane.shape != (4,) or abs(norm(plane[:3]) - 1.0) > 1e-6 or plane[2] <= 0:
        raise PerceptionInputError(
            f"table_plane must be [a, b, c, d] with a unit normal pointing up, got {plane.tolist()}"
        )
    normal = plane[:3]
    first, second = _plane_basis(normal, np.asarray(toward, dtype=np.float64))
    flat = np.stack([matmul(pts, first), matmul(pts, second)], axis=1)
    direction, low, high = _min_area_rectangle(flat)
    extent_2d = high - low
    centre_2d = (low + high) / 2
    x = direction[0] * first + direction[1] * second
    y_in_plane = -direction[1] * first + direction[0] * second
    if extent_2d[1] > extent_2d[0]:  # make x the longer side
        x, extent_2d = y_in_plane, extent_2d[::-1]
    if matmul(x, toward) < 0:
        x = -x
    y = np.cross(normal, x)
    # Footprint centre (in the plane coordinates) lifted onto the plane, then up by half the height.
    height = float(max(0.0, (matmul(pts, normal) + plane[3]).max()))
    centre_axis = direction * centre_2d[0] + np.array([-direction[1], direction[0]]) * centre_2d[1]
    on_plane = centre_axis[0] * first + centre_axis[1] * second
    on_plane -= (matmul(on_plane, normal) + plane[3]) * normal
    centre = on_plane + normal * height / 2
    extents = np.array([extent_2d[0], extent_2d[1], height])
    return OrientedBox(centre, np.stack([x, y, normal], axis=1), extents)
