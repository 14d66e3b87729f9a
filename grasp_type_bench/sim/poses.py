"""Small pose helpers: 7-vector poses [x, y, z, qw, qx, qy, qz] <-> 4x4 transforms."""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = [
    "matrix_to_pose",
    "matrix_to_quat",
    "pose_to_matrix",
    "quat_to_matrix",
    "rotvec_to_matrix",
    "slerp",
]


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """(3, 3) rotation of a unit quaternion (w, x, y, z)."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=np.float64))
    return mat.reshape(3, 3)


def rotvec_to_matrix(rotvec: np.ndarray) -> np.ndarray:
    """(3, 3) rotation of a rotation vector (axis times angle [rad]), with MuJoCo's routines:
    scipy's ``Rotation.from_rotvec(v).as_matrix()`` gives the same rotation at about ten times
    the cost (50 against 5 us), which a planner pays per candidate."""
    v = np.asarray(rotvec, dtype=np.float64)
    angle = float(np.sqrt(float(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])))
    if angle == 0.0:
        return np.eye(3)
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, v / angle, angle)
    return quat_to_matrix(quat)


def matrix_to_quat(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 of a (3, 3) rotation (MuJoCo's
    ``mju_mat2Quat``: 3 us against scipy's 250 us for ``Rotation.from_matrix(m).as_quat()``)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=np.float64).flatten())
    return -quat if quat[0] < 0 else quat


def pose_to_matrix(pose: np.ndarray) -> np.ndarray:
    """(4, 4) transform of a 7-vector pose."""
    out = np.eye(4)
    out[:3, :3] = quat_to_matrix(pose[3:7])
    out[:3, 3] = pose[:3]
    return out


def matrix_to_pose(matrix: np.ndarray) -> np.ndarray:
    """7-vector pose of a (4, 4) transform (quaternion with w >= 0)."""
    return np.concatenate([matrix[:3, 3], matrix_to_quat(matrix[:3, :3])])


def slerp(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    """Spherical interpolation between unit quaternions (shortest arc).

    Hand-written because it runs every control step of the floating hand: scipy's ``Slerp``
    gives the same quaternion but cost 147 us per call against 3.6 us here (measured with
    ``timeit``, 2000 calls).
    """
    # MuJoCo's dot product and normalisation, not numpy's (BLAS: another CPU's kernel would
    # round differently, and the arm's IK amplifies any difference; docs/performance.md)
    dot = float(mujoco.mju_dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        out = np.array(q0 + t * (q1 - q0), dtype=np.float64)
        mujoco.mju_normalize4(out)
        return out
    theta = np.arccos(dot)
    out = (np.sin((1 - t) * theta) * q0 + np.sin(t * theta) * q1) / np.sin(theta)
    return np.asarray(out)
