"""BLAS-free linear algebra for the planning path: the same bits on every CPU.

OpenBLAS chooses its kernels by CPU at load time (SkylakeX, Haswell, Sandybridge, ...;
``OPENBLAS_CORETYPE`` forces one), and kernels round differently: with or without fused
multiply-adds, in other blockings. numpy's ``@`` (``matmul``, ``dot``), ``numpy.linalg`` and
``scipy.linalg`` call them, so a plan computed with them changes in the last bits from one CPU to
another, and a trial amplifies such a difference (a MAP coordinate crossing a rounding grid line,
an oracle choosing another candidate; docs/performance.md, "BLAS kernels").

The functions here compute what perception, the planners and MAP inference need without BLAS:
products as numpy elementwise multiplications summed by ``numpy.sum`` (numpy's own loops, which
no BLAS kernel touches), and the 3x3 symmetric eigen decomposition and the Cholesky factor with
MuJoCo's plain-C routines (``mju_eig3``, ``mju_cholFactor``), as the arm IK does
(:mod:`grasp_type_bench.sim.ik`). They are written for the small operands of planning (3x3
rotations, 14-D configurations, one 8000-voxel projection), not for speed on large ones.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "cholesky",
    "cross3",
    "eigh3",
    "lower_inverse",
    "matmul",
    "norm",
    "runnable_blas_kernels",
]

FloatArray = NDArray[np.float64]
#: Most products held at once by :func:`matmul` (32 MiB of float64).
_MAX_PRODUCTS = 1 << 22


def matmul(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """``a @ b`` (numpy's broadcasting and vector rules) without BLAS.

    Each output entry is ``numpy.sum`` over the products ``a[..., i, j] * b[..., j, k]``: numpy
    multiplies and adds (no fused multiply-add, no CPU-chosen blocking), the same on every CPU.

    Args:
        a: (..., n, m) or (m,) float array.
        b: (..., m, k) or (m,) float array.

    Returns:
        (..., n, k) float64, with the vector axes dropped as ``@`` drops them (two vectors give a
        0-d array).
    """
    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    if x.ndim == 0 or y.ndim == 0:
        raise ValueError(f"matmul needs arrays of at least 1 dimension; got {x.shape}, {y.shape}")
    x2 = x[None, :] if x.ndim == 1 else x
    y2 = y[:, None] if y.ndim == 1 else y
    if x2.shape[-1] != y2.shape[-2]:
        raise ValueError(f"matmul: shapes {x.shape} and {y.shape} do not align")
    m, k = y2.shape[-2:]
    if x2.ndim == 2 == y2.ndim and len(x2) * m * k > _MAX_PRODUCTS:
        # a batch (e.g. many grids through the PCA) in blocks of rows, to bound the memory of the
        # products; each output entry is summed in the same order as unblocked
        step = max(1, _MAX_PRODUCTS // (m * k))
        out = np.concatenate([_products(x2[i : i + step], y2) for i in range(0, len(x2), step)])
    else:
        out = _products(x2, y2)
    if x.ndim == 1:
        out = out[..., 0, :]
    if y.ndim == 1:
        out = out[..., 0]
    return np.asarray(out)


def _products(x: FloatArray, y: FloatArray) -> FloatArray:
    # a C-ordered product array whatever the operands' memory order, so that numpy's reduction
    # (and with it the order of the additions) depends on the shapes only
    return np.asarray(np.multiply(x[..., :, :, None], y[..., None, :, :], order="C").sum(axis=-2))


def cross3(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """``numpy.cross`` of two 3-vectors, the same bits (the same products and differences) at a
    fraction of its cost on single vectors: 2 µs against 11 µs (numpy's handles any axis and
    broadcasting), measured; the candidate sampler calls it twice per candidate."""
    a0, a1, a2 = (float(v) for v in np.asarray(a, dtype=np.float64).ravel())
    b0, b1, b2 = (float(v) for v in np.asarray(b, dtype=np.float64).ravel())
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def norm(vector: ArrayLike) -> float:
    """Euclidean norm of a vector (of all its entries) without BLAS.

    Drop-in for ``numpy.linalg.norm(vector)``, which computes ``sqrt(x.dot(x))`` with BLAS's
    ``ddot``: its kernels round differently even on three entries (SkylakeX against Haswell).
    """
    flat = np.asarray(vector, dtype=np.float64).ravel()
    return float(np.sqrt(np.sum(flat * flat)))


def eigh3(matrix: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Eigen decomposition of a symmetric 3x3 matrix with ``mujoco.mju_eig3`` (Jacobi rotations).

    Drop-in for ``numpy.linalg.eigh`` on one 3x3 matrix (whose LAPACK routine calls BLAS).

    Args:
        matrix: (3, 3) symmetric float matrix.

    Returns:
        ``(values, vectors)``: (3,) eigenvalues in ascending order and (3, 3) orthonormal
        eigenvectors as columns (``vectors[:, i]`` belongs to ``values[i]``); each vector's
        sign is arbitrary, as numpy's.
    """
    import mujoco  # here, not at the top: the CLI's parser imports this module (through
    # planners.base), and must not pay for MuJoCo

    mat = np.ascontiguousarray(matrix, dtype=np.float64)
    if mat.shape != (3, 3):
        raise ValueError(f"eigh3 needs a (3, 3) matrix; got {mat.shape}")
    values, vectors, quat = np.zeros(3), np.zeros(9), np.zeros(4)
    mujoco.mju_eig3(values, vectors, quat, mat.reshape(9))
    # mju_eig3 sorts the eigenvalues in descending order; numpy's order is ascending
    return values[::-1].copy(), vectors.reshape(3, 3)[:, ::-1].copy()


def cholesky(matrix: ArrayLike) -> FloatArray:
    """Lower Cholesky factor L (``matrix = L Lᵀ``) with ``mujoco.mju_cholFactor``.

    Args:
        matrix: (n, n) symmetric positive definite float matrix.

    Raises:
        ValueError: The matrix is not square or not positive definite (rank below n).
    """
    import mujoco

    mat = np.array(matrix, dtype=np.float64, order="C")
    if mat.ndim != 2 or mat.shape[0] != mat.shape[1]:
        raise ValueError(f"cholesky needs a square matrix; got {mat.shape}")
    # mindiag 0: a non-positive pivot is reported through the rank, not clamped
    rank = mujoco.mju_cholFactor(mat, 0.0)
    if rank != mat.shape[0]:
        raise ValueError(f"cholesky: the matrix is not positive definite (rank {rank})")
    return np.tril(mat)  # the factor is written into the lower triangle only


def lower_inverse(lower: ArrayLike) -> FloatArray:
    """Inverse of a lower-triangular matrix by forward substitution.

    Hand-written because the maintained routines (``scipy.linalg.solve_triangular``, LAPACK's
    ``dtrtri``) call BLAS and MuJoCo has no plain triangular solve; it runs once per GMM
    component when a model loads (14x14).

    Args:
        lower: (n, n) lower-triangular float matrix with a non-zero diagonal.
    """
    mat = np.asarray(lower, dtype=np.float64)
    n = mat.shape[0]
    inv = np.zeros((n, n))
    for i in range(n):
        # row i of L X = I: L[i, i] X[i] = e_i - sum_{j < i} L[i, j] X[j]
        rhs = -np.sum(mat[i, :i, None] * inv[:i], axis=0)
        rhs[i] += 1.0
        inv[i] = rhs / mat[i, i]
    return inv


#: OpenBLAS x86-64 kernels (``OPENBLAS_CORETYPE`` values) with the CPU flags each needs.
_KERNEL_FLAGS: dict[str, tuple[str, ...]] = {
    "SkylakeX": ("avx512f", "avx512dq", "avx512bw", "avx512vl"),
    "Haswell": ("avx2", "fma"),
    "Sandybridge": ("avx",),
}


def runnable_blas_kernels() -> list[str]:
    """The OpenBLAS kernels (``OPENBLAS_CORETYPE`` values) this CPU can run, of SkylakeX,
    Haswell and Sandybridge: what a check that results do not depend on the kernel compares.

    Read from the CPU flags in ``/proc/cpuinfo`` (Linux, x86-64); where that is unreadable,
    Sandybridge only (AVX, which every x86-64 CPU of the last decade has).
    """
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as handle:
            flags = next(
                set(line.split(":", 1)[1].split()) for line in handle if line.startswith("flags")
            )
    except (OSError, StopIteration):
        return ["Sandybridge"]
    return [name for name, needs in _KERNEL_FLAGS.items() if all(f in flags for f in needs)]
