"""PCA of voxel grids, 8000 → 15 (paper Sec. III-B), stored as plain arrays in an npz file.

The fit is scikit-learn's ``PCA(svd_solver="full")`` (as in the authors' code); the fitted arrays
(``components_``, ``mean_``, ``explained_variance_`` ...) are kept and the projection is rebuilt
from them with the same arithmetic as ``PCA.transform``, so a saved and reloaded model gives
bit-identical features and no pickle is ever loaded.
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from grasp_type_bench._linalg import matmul
from grasp_type_bench.errors import AssetNotFoundError, ConfigError
from grasp_type_bench.perception.errors import PCAFileError, PerceptionInputError

__all__ = ["PCA_FORMAT", "PCA_SCHEMA_VERSION", "VoxelPCA"]

FloatArray = NDArray[np.float64]

#: Written into every file; a file with another version is refused.
PCA_SCHEMA_VERSION = 1
#: Identifies the file kind.
PCA_FORMAT = "grasp_type_bench.VoxelPCA"
_KEYS = (
    "format",
    "schema_version",
    "grid_shape",
    "components",
    "mean",
    "explained_variance",
    "explained_variance_ratio",
    "singular_values",
    "noise_variance",
    "n_samples",
    "whiten",
)


class VoxelPCA:
    """A fitted PCA from flattened occupancy grids to low-dimensional visual features.

    Build one with :meth:`fit` or :meth:`load`, not the constructor.

    Attributes:
        components: (k, D) principal axes in feature space (sklearn ``components_``).
        mean: (D,) per-voxel mean of the training grids (``mean_``).
        explained_variance: (k,) variance along each component (``explained_variance_``).
        explained_variance_ratio: (k,) fraction of the total variance
            (``explained_variance_ratio_``).
        singular_values: (k,) singular values (``singular_values_``).
        noise_variance: sklearn ``noise_variance_``.
        n_samples: Number of training grids.
        whiten: Whether features are scaled to unit variance.
        grid_shape: Shape of one grid, e.g. ``(20, 20, 20)``; ``D`` is its product.
    """

    def __init__(
        self,
        *,
        components: np.ndarray,
        mean: np.ndarray,
        explained_variance: np.ndarray,
        explained_variance_ratio: np.ndarray,
        singular_values: np.ndarray,
        noise_variance: float,
        n_samples: int,
        whiten: bool,
        grid_shape: tuple[int, ...],
    ) -> None:
        self.grid_shape = tuple(int(s) for s in grid_shape)
        dim = int(np.prod(self.grid_shape))
        self.components = _array(components, "components", 2)
        k = self.components.shape[0]
        if self.components.shape[1] != dim or k < 1:
            raise PCAFileError(
                f"VoxelPCA components must be (k >= 1, {dim}) for grids {self.grid_shape}, "
                f"got {self.components.shape}"
            )
        self.mean = _array(mean, "mean", 1, dim)
        self.explained_variance = _array(explained_variance, "explained_variance", 1, k)
        self.explained_variance_ratio = _array(
            explained_variance_ratio, "explained_variance_ratio", 1, k
        )
        self.singular_values = _array(singular_values, "singular_values", 1, k)
        self.noise_variance = float(noise_variance)
        self.n_samples = int(n_samples)
        self.whiten = bool(whiten)
        # Same arithmetic as sklearn's PCA._transform: project, then subtract the projected mean.
        # BLAS-free products (the same bits on every CPU, grasp_type_bench._linalg)
        self._mean_projection = matmul(self.mean.reshape(1, -1), self.components.T)
        scale = np.sqrt(self.explained_variance)
        scale[scale < np.finfo(np.float64).eps] = np.finfo(np.float64).eps
        self._scale = scale

    @property
    def n_components(self) -> int:
        """Number of output features k."""
        return int(self.components.shape[0])

    @classmethod
    def fit(cls, grids: np.ndarray, n_components: int = 15, *, whiten: bool = False) -> VoxelPCA:
        """Fit on training grids with scikit-learn ``PCA(svd_solver="full")``.

        Args:
            grids: (n, 20, 20, 20) bool/float occupancy grids (or any (n, *grid_shape)).
            n_components: Output dimension k (paper: 15); at most ``min(n, D)``.
            whiten: Scale features to unit variance (paper: no).

        Returns:
            The fitted model.

        Raises:
            ConfigError: if there are fewer grids than components.
        """
        from sklearn.decomposition import PCA

        data = np.asarray(grids)
        if data.ndim < 2 or data.shape[0] == 0:
            raise PerceptionInputError(
                f"VoxelPCA.fit needs (n, *grid_shape) grids, got {data.shape}"
            )
        grid_shape = data.shape[1:]
        flat = data.reshape(data.shape[0], -1).astype(np.float64)
        limit = min(flat.shape)
        if isinstance(n_components, bool) or not isinstance(n_components, int):
            raise ConfigError(f"n_components must be an integer, got {n_components!r}")
        if not 1 <= n_components <= limit:
            raise ConfigError(
                f"n_components must be between 1 and min(n_grids, n_voxels) = {limit}, "
                f"got {n_components} (fitting on {flat.shape[0]} grids of {flat.shape[1]} voxels)"
            )
        pca = PCA(n_components=n_components, svd_solver="full", whiten=whiten).fit(flat)
        return cls(
            components=pca.components_,
            mean=pca.mean_,
            explained_variance=pca.explained_variance_,
            explained_variance_ratio=pca.explained_variance_ratio_,
            singular_values=pca.singular_values_,
            noise_variance=float(pca.noise_variance_),
            n_samples=flat.shape[0],
            whiten=whiten,
            grid_shape=grid_shape,
        )

    def transform(self, grids: np.ndarray) -> FloatArray:
        """Project grids to features.

        Args:
            grids: One grid ``grid_shape`` (or flat ``(D,)``), or a batch ``(n, *grid_shape)``
                (or ``(n, D)``), bool or float.

        Returns:
            (k,) float64 features for one grid, (n, k) for a batch.
        """
        data = np.asarray(grids)
        dim = self.components.shape[1]
        single = data.shape in (self.grid_shape, (dim,))
        if single:
            flat = data.reshape(1, dim)
        elif data.ndim >= 2 and data.shape[1:] in (self.grid_shape, (dim,)):
            flat = data.reshape(data.shape[0], dim)
        else:
            raise PerceptionInputError(
                f"VoxelPCA.transform expects grids of shape {self.grid_shape} (or {dim} flat), "
                f"one or a batch, got {data.shape}"
            )
        out = matmul(flat.astype(np.float64), self.components.T)
        out -= self._mean_projection
        if self.whiten:
            out /= self._scale
        return out[0] if single else out

    def inverse_transform(self, features: np.ndarray) -> FloatArray:
        """Reconstruct (soft) grids from features: (k,) → grid_shape, (n, k) → (n, *grid_shape)."""
        feats = np.asarray(features, dtype=np.float64)
        single = feats.ndim == 1
        feats = feats.reshape(-1, self.n_components)
        if self.whiten:
            feats = feats * self._scale
        flat = matmul(feats, self.components) + self.mean
        return flat.reshape(self.grid_shape) if single else flat.reshape(-1, *self.grid_shape)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the model as a plain-array npz (atomically: temp file, then rename).

        Args:
            path: Destination file; parent folders are created.

        Returns:
            The path written.
        """
        dest = Path(path)
        dest.parent.mkdir(parents=True, exist_ok=True)
        arrays = {
            "format": np.array(PCA_FORMAT),
            "schema_version": np.array(PCA_SCHEMA_VERSION, dtype=np.int64),
            "grid_shape": np.array(self.grid_shape, dtype=np.int64),
            "components": self.components,
            "mean": self.mean,
            "explained_variance": self.explained_variance,
            "explained_variance_ratio": self.explained_variance_ratio,
            "singular_values": self.singular_values,
            "noise_variance": np.array(self.noise_variance),
            "n_samples": np.array(self.n_samples, dtype=np.int64),
            "whiten": np.array(self.whiten),
        }
        fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)  # type: ignore[arg-type]
            os.replace(tmp, dest)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return dest

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> VoxelPCA:
        """Read a model written by :meth:`save` (never unpickles anything).

        Raises:
            AssetNotFoundError: if the file does not exist.
            PCAFileError: if it is not a VoxelPCA npz, lacks keys or has another schema version.
        """
        src = Path(path)
        if not src.is_file():
            raise AssetNotFoundError(
                f"no VoxelPCA file at {src}: fit one with VoxelPCA.fit(...).save(path)"
            )
        try:
            with np.load(src, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
        except (ValueError, OSError, zipfile.BadZipFile) as exc:
            raise PCAFileError(f"{src} is not a readable plain-array npz file: {exc}") from exc
        fmt = str(arrays.get("format", ""))
        if fmt != PCA_FORMAT:
            raise PCAFileError(
                f"{src} is not a VoxelPCA file: format {fmt!r}, expected {PCA_FORMAT!r}"
            )
        version = arrays.get("schema_version")
        if version is None or version.shape != () or int(version) != PCA_SCHEMA_VERSION:
            shown = None if version is None else version.tolist()
            raise PCAFileError(
                f"{src} has VoxelPCA schema version {shown}, this grasp-type-bench reads version "
                f"{PCA_SCHEMA_VERSION}: refit the PCA (VoxelPCA.fit) and save it again"
            )
        missing = [key for key in _KEYS if key not in arrays]
        if missing:
            raise PCAFileError(f"{src} lacks VoxelPCA arrays {missing}")
        return cls(
            components=arrays["components"],
            mean=arrays["mean"],
            explained_variance=arrays["explained_variance"],
            explained_variance_ratio=arrays["explained_variance_ratio"],
            singular_values=arrays["singular_values"],
            noise_variance=float(arrays["noise_variance"]),
            n_samples=int(arrays["n_samples"]),
            whiten=bool(arrays["whiten"]),
            grid_shape=tuple(int(s) for s in arrays["grid_shape"]),
        )


def _array(value: np.ndarray, name: str, ndim: int, length: int | None = None) -> FloatArray:
    # C order whatever was given (sklearn's fit or a file): the same numbers in another memory
    # order take other BLAS code paths and round differently
    arr = np.array(value, dtype=np.float64, order="C")
    if arr.ndim != ndim or (length is not None and arr.shape[0] != length):
        want = f"({length},)" if length is not None else f"{ndim}-D"
        raise PCAFileError(f"VoxelPCA {name} must be {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise PCAFileError(f"VoxelPCA {name} has non-finite values")
    arr.setflags(write=False)
    return arr
