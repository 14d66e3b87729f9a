"""Small pose helpers: 7-vector poses [x, y, z, qw, qx, qy, qz] <-> 4x4 transforms."""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["matrix_to_pose", "pose_to_matrix", "quat_to_matrix", "slerp"]


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """(3, 3) rotation of a unit quaternion (w, x, y, z)."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=np.float64))
    return mat.reshape(3, 3)


def pose_to_matrix(pose: np.ndarray) -> np.ndarray:
    """(4, 4) transform of a 7-vector pose."""
    out = np.eye(4)
    out[:3, :3] = quat_to_matrix(pose[3:7])
    out[:3, 3] = pose[:3]
    return out


def matrix_to_pose(matrix: np.ndarray) -> np.ndarray:
    """7-vector pose of a (4, 4) transform (quaternion with w >= 0)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(matrix[:3, :3]).flatten())
    if quat[0] < 0:
        quat = -quat
    return np.concatenate([matrix[:3, 3], quat])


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
