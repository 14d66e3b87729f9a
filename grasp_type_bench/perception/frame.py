"""Object frame from the principal axes of the segmented cloud, and the oriented bounding box.

Paper Sec. III-B: "estimate the first and second principal axes of the segmented object to create
a right-handed reference frame ... the center of the voxel grid [is] the centroid of the points".

Sign convention (principal axes have no sign of their own). With ``r`` the unit reference
direction (in :func:`~grasp_type_bench.perception.extract_features`: from the centroid toward the
camera centre, which lies above and in front of the table):

* ``x`` = first principal axis (largest variance), signed so that ``x · r >= 0``;
* ``y`` = second principal axis, signed so that ``z = x × y`` has ``z · r >= 0``;
* ``z = x × y`` (right-handed by construction; ± the third principal axis).

For an object lying on the table (long axes horizontal) this gives ``z`` up and ``x`` toward the
camera; for an upright one (long axis vertical) ``x`` up and ``z`` toward the camera. The frame
only flips where an axis is perpendicular to ``r`` (e.g. a lying object whose long axis crosses
the line of sight), or where two principal variances are equal (symmetric objects).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from grasp_type_bench._linalg import cross3, eigh3, matmul, norm
from grasp_type_bench.perception.errors import PerceptionInputError

__all__ = ["ObjectFrame", "OrientedBox", "object_frame", "oriented_box"]

FloatArray = NDArray[np.float64]


def _frozen(value: object, shape: tuple[int, ...], name: str) -> FloatArray:
    arr = np.array(value, dtype=np.float64)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise PerceptionInputError(f"{name} must be a finite {shape} array, got {arr.shape}")
    arr.setflags(write=False)
    return arr


def _check_rotation(rotation: FloatArray, name: str) -> None:
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6) or np.linalg.det(rotation) < 0:
        raise PerceptionInputError(
            f"{name} must be a right-handed rotation (orthonormal columns, det +1), "
            f"got {rotation.tolist()}"
        )


@dataclass(frozen=True, eq=False)
class ObjectFrame:
    """A right-handed object frame in the world.

    Attributes:
        origin: (3,) world position of the frame origin [m] (centroid of the segmented points).
        rotation: (3, 3) rotation whose columns are the object x, y, z axes in world coordinates.
    """

    origin: FloatArray
    rotation: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin", _frozen(self.origin, (3,), "ObjectFrame.origin"))
        rot = _frozen(self.rotation, (3, 3), "ObjectFrame.rotation")
        _check_rotation(rot, "ObjectFrame.rotation")
        object.__setattr__(self, "rotation", rot)

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> ObjectFrame:
        """Frame from a (4, 4) object-to-world homogeneous transform."""
        mat = np.asarray(matrix, dtype=np.float64)
        if mat.shape != (4, 4):
            raise PerceptionInputError(f"ObjectFrame matrix must be (4, 4), got {mat.shape}")
        return cls(mat[:3, 3], mat[:3, :3])

    @property
    def matrix(self) -> FloatArray:
        """(4, 4) object-to-world homogeneous transform."""
        mat = np.eye(4)
        mat[:3, :3] = self.rotation
        mat[:3, 3] = self.origin
        return mat

    def to_object(self, points: np.ndarray) -> FloatArray:
        """World points (..., 3) [m] expressed in this frame."""
        return matmul(np.asarray(points, dtype=np.float64) - self.origin, self.rotation)

    def to_world(self, points: np.ndarray) -> FloatArray:
        """Object-frame points (..., 3) [m] expressed in the world."""
        return matmul(points, self.rotation.T) + self.origin


@dataclass(frozen=True, eq=False)
class OrientedBox:
    """An oriented bounding box.

    Attributes:
        center: (3,) world position of the box centre [m].
        rotation: (3, 3) rotation whose columns are the box axes in world coordinates.
        extents: (3,) full side lengths along the box axes [m].
    """

    center: FloatArray
    rotation: FloatArray
    extents: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _frozen(self.center, (3,), "OrientedBox.center"))
        rot = _frozen(self.rotation, (3, 3), "OrientedBox.rotation")
        _check_rotation(rot, "OrientedBox.rotation")
        object.__setattr__(self, "rotation", rot)
        ext = _frozen(self.extents, (3,), "OrientedBox.extents")
        if np.any(ext < 0):
            raise PerceptionInputError(f"OrientedBox.extents must be >= 0 [m], got {ext.tolist()}")
        object.__setattr__(self, "extents", ext)

    def corners(self) -> FloatArray:
        """(8, 3) world corners [m], in sign-pattern order (-,-,-), (-,-,+) ... (+,+,+)."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return self.center + matmul(signs * (self.extents / 2), self.rotation.T)

    def world_aligned(self) -> OrientedBox:
        """The same box with its axes relabelled to those nearest world x, y, z (docs/method.md §4).

        Axis 2 is the box axis most parallel to world z, signed to point up; axis 0 is the one of
        the other two most parallel to world x, signed to point along +x; axis 1 = axis 2 × axis 0
        completes the right-handed frame. Extents are permuted with the axes; the box (centre,
        corners) is unchanged. Computed once per box (the planners' checks ask for it per
        candidate; the box is immutable).
        """
        cached = self.__dict__.get("_world_aligned")
        if cached is not None:
            return cached
        rot = self.rotation
        k_z = int(np.argmax(np.abs(rot[2])))
        rest = [k for k in range(3) if k != k_z]
        k_x = max(rest, key=lambda k: abs(rot[0, k]))
        k_y = next(k for k in rest if k != k_x)
        z = rot[:, k_z] * (1.0 if rot[2, k_z] >= 0 else -1.0)
        x = rot[:, k_x] * (1.0 if rot[0, k_x] >= 0 else -1.0)
        y = cross3(z, x)
        extents = self.extents[[k_x, k_y, k_z]]
        out = OrientedBox(self.center, np.stack([x, y, z], axis=1), extents)
        object.__setattr__(self, "_world_aligned", out)
        return out


def object_frame(points: np.ndarray, toward: np.ndarray) -> ObjectFrame:
    """Object frame of a cloud: centroid origin, principal axes, signs fixed by ``toward``.

    Args:
        points: (N, 3) segmented object points [m], N >= 3.
        toward: (3,) reference direction (need not be unit) that fixes the axis signs: ``x`` and
            ``z`` have non-negative components along it (see the module docstring).

    Returns:
        The right-handed frame: ``x`` first, ``y`` second principal axis, ``z = x × y``.

    Raises:
        PerceptionInputError: if there are fewer than 3 points or ``toward`` is zero.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 3:
        raise PerceptionInputError(f"object_frame needs (N >= 3, 3) points, got {pts.shape}")
    ref = np.asarray(toward, dtype=np.float64)
    length = norm(ref) if ref.shape == (3,) else 0.0
    if not length > 0 or not np.isfinite(length):
        raise PerceptionInputError(f"toward must be a finite non-zero (3,) vector, got {toward!r}")
    ref = ref / length
    origin = pts.mean(axis=0)
    centred = pts - origin
    # scatter matrix and its eigenvectors without BLAS (the same bits on every CPU: _linalg)
    _, vecs = eigh3(matmul(centred.T, centred))  # ascending eigenvalues
    x = vecs[:, 2] if matmul(vecs[:, 2], ref) >= 0 else -vecs[:, 2]
    y = vecs[:, 1]
    if matmul(np.cross(x, y), ref) < 0:
        y = -y
    z = np.cross(x, y)
    z /= norm(z)
    y = np.cross(z, x)  # re-orthogonalise to machine precision
    return ObjectFrame(origin, np.stack([x, y, z], axis=1))


def oriented_box(points: np.ndarray, frame: ObjectFrame) -> OrientedBox:
    """Bounding box of ``points`` along ``frame``'s axes (extents from the min/max per axis).

    Args:
        points: (N, 3) world points [m], N >= 1.
        frame: The frame whose axes the box follows.

    Returns:
        The box with ``rotation = frame.rotation``; its centre is the middle of the extents,
        not the frame origin (the centroid).
    """
    local = frame.to_object(points)
    if local.ndim != 2 or len(local) == 0:
        raise PerceptionInputError(f"oriented_box needs (N >= 1, 3) points, got {local.shape}")
    low, high = local.min(axis=0), local.max(axis=0)
    center = frame.to_world((low + high) / 2)
    return OrientedBox(center, frame.rotation, high - low)
