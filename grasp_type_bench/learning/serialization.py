"""Model files: one ``.npz`` holding a complete planner model, never pickled.

Layout (schema ``grasp_type_bench.grasp_model``, version :data:`MODEL_SCHEMA_VERSION`):

- ``meta.json``: a 0-d string array holding JSON: schema name and version, the protocol hash the
  training data was collected under, the training config, provenance metadata, the model keys.
- ``model/<key>/{coef, intercept, gmm_weights, gmm_means, gmm_covariances}`` for each model, where
  ``<key>`` is a grasp type label (``precision``, ``power``) or ``type_free``.
- ``pca/<name>``: the fitted ``VoxelPCA`` arrays, the same set its own ``save`` writes (absent
  for feature-trained models).

Loading rebuilds every object from these arrays with ``allow_pickle=False``, after reading every
array and checking the metadata, shapes, dtypes and finiteness: any damage is a
:class:`~grasp_type_bench.learning.errors.ModelFileError` naming the file and what is wrong.
"""

from __future__ import annotations

import json
import struct
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from grasp_type_bench._atomic import atomic_file
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.learning.dataset import FEATURE_DIM, THETA_DIM
from grasp_type_bench.learning.errors import (
    ModelFileError,
    ModelNotFoundError,
    ProtocolMismatchError,
)
from grasp_type_bench.learning.models import GraspModelConfig, TypeGraspModel
from grasp_type_bench.learning.training import TrainedModels

if TYPE_CHECKING:
    from grasp_type_bench.perception.pca import VoxelPCA

__all__ = [
    "MODEL_SCHEMA",
    "MODEL_SCHEMA_VERSION",
    "load_models",
    "save_models",
]

MODEL_SCHEMA = "grasp_type_bench.grasp_model"
MODEL_SCHEMA_VERSION = 1
META_KEY = "meta.json"
TYPE_FREE_KEY = "type_free"
_FIELDS = ("coef", "intercept", "gmm_weights", "gmm_means", "gmm_covariances")


def _model_arrays(key: str, model: TypeGraspModel) -> dict[str, np.ndarray]:
    return {f"model/{key}/{name}": np.asarray(getattr(model, name)) for name in _FIELDS}


def save_models(models: TrainedModels, path: str | Path) -> Path:
    """Write ``models`` to ``path`` (``.npz``, written atomically); returns the path.

    Args:
        models: The trained models (PCA, per-type models, type-free model).
        path: Destination file; ``.npz`` is appended if missing.
    """
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    arrays: dict[str, np.ndarray] = {}
    for t, model in models.type_models.items():
        arrays.update(_model_arrays(t.label, model))
    arrays.update(_model_arrays(TYPE_FREE_KEY, models.type_free))
    if models.pca is not None:
        arrays.update({f"pca/{k}": v for k, v in _pca_arrays(models.pca).items()})
    meta = {
        "schema": MODEL_SCHEMA,
        "schema_version": MODEL_SCHEMA_VERSION,
        "protocol_hash": models.protocol_hash,
        "type_models": [t.label for t in models.type_models],
        "has_pca": models.pca is not None,
        "config": _config_dict(models.config),
        "metadata": dict(models.metadata),
    }
    arrays[META_KEY] = np.array(json.dumps(meta, sort_keys=True))
    with atomic_file(path) as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    return path


def _config_dict(config: GraspModelConfig) -> dict[str, Any]:
    from dataclasses import asdict

    return asdict(config)


# Everything np.load and the zip/zlib layers under it raise for a damaged file.
_DAMAGE = (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error, struct.error)

_ZIP_MAGIC = b"PK\x03\x04"

#: (shape, with K the number of GMM components) of each model array.
_SHAPES: dict[str, tuple[int | str, ...]] = {
    "coef": (FEATURE_DIM + THETA_DIM,),
    "intercept": (),
    "gmm_weights": ("K",),
    "gmm_means": ("K", THETA_DIM),
    "gmm_covariances": ("K", THETA_DIM, THETA_DIM),
}


def _read_arrays(path: Path) -> dict[str, np.ndarray]:
    """Every array of the file, read eagerly so damage anywhere surfaces here."""
    try:
        with open(path, "rb") as fh:
            magic = fh.read(4)
    except OSError as exc:
        raise ModelFileError(f"cannot read model file {path}: {exc}") from None
    if magic != _ZIP_MAGIC:
        raise ModelFileError(
            f"{path} is not a grasp-type-bench model file (not an npz archive: it starts with "
            f"{magic!r}, not {_ZIP_MAGIC!r})"
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            # C order whatever the file stored: the same arrays in Fortran order would take other
            # BLAS code paths and move plans by float round-off (amplified by the simulation)
            return {key: _c_order(data[key]) for key in data.files}
    except _DAMAGE as exc:
        raise ModelFileError(
            f"{path} is not a grasp-type-bench model file: it is truncated or corrupt "
            f"({type(exc).__name__}: {exc}). Copy it again or retrain it with "
            "`grasp-type-bench train`."
        ) from None


def _c_order(array: np.ndarray) -> np.ndarray:
    """``array`` in C order (0-d and C-ordered arrays as they are)."""
    return array if array.flags.c_contiguous else np.ascontiguousarray(array)


def _meta_field(path: Path, meta: Mapping[str, Any], key: str, kind: type) -> Any:
    value = meta.get(key)
    if isinstance(value, bool) and kind is not bool:
        value = None  # JSON true/false is no number or string here
    if not isinstance(value, kind):
        raise ModelFileError(
            f"{path} has a damaged {META_KEY!r}: {key!r} must be a {kind.__name__}, "
            f"got {meta.get(key)!r}"
        )
    return value


def _read_meta(path: Path, arrays: Mapping[str, np.ndarray]) -> dict[str, Any]:
    if META_KEY not in arrays:
        raise ModelFileError(f"{path} is not a grasp-type-bench model file (no {META_KEY!r} entry)")
    raw = arrays[META_KEY]
    if raw.shape != () or raw.dtype.kind != "U":
        raise ModelFileError(
            f"{path} has a damaged {META_KEY!r}: expected a JSON string, got a {raw.dtype} array "
            f"of shape {raw.shape}"
        )
    try:
        meta = json.loads(str(raw))
    except ValueError as exc:
        raise ModelFileError(f"{path} has a damaged {META_KEY!r}: not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise ModelFileError(
            f"{path} has a damaged {META_KEY!r}: expected a JSON object, got {type(meta).__name__}"
        )
    if meta.get("schema") != MODEL_SCHEMA:
        raise ModelFileError(
            f"{path} is not a grasp-type-bench model file (schema {meta.get('schema')!r}, "
            f"expected {MODEL_SCHEMA!r})"
        )
    version = meta.get("schema_version")
    if version != MODEL_SCHEMA_VERSION or isinstance(version, bool):
        raise ModelFileError(
            f"{path} has model schema version {version!r}; this grasp-type-bench reads version "
            f"{MODEL_SCHEMA_VERSION}. Retrain the model with `grasp-type-bench train`."
        )
    _meta_field(path, meta, "protocol_hash", str)
    _meta_field(path, meta, "has_pca", bool)
    _meta_field(path, meta, "config", dict)
    _meta_field(path, meta, "metadata", dict)
    labels = _meta_field(path, meta, "type_models", list)
    valid = [t.label for t in GraspType]
    if not labels or len(set(map(str, labels))) != len(labels) or not set(labels) <= set(valid):
        raise ModelFileError(
            f"{path} has a damaged {META_KEY!r}: 'type_models' must list distinct grasp types "
            f"of {valid}, got {labels!r}"
        )
    return meta


def _model_array(path: Path, arrays: Mapping[str, np.ndarray], name: str) -> np.ndarray:
    if name not in arrays:
        raise ModelFileError(f"{path} is missing model array {name!r}")
    arr = arrays[name]
    if arr.dtype.kind != "f":
        raise ModelFileError(f"{path}: model array {name!r} has dtype {arr.dtype}; expected float")
    if not np.isfinite(arr).all():
        bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
        raise ModelFileError(
            f"{path}: model array {name!r} has {bad} non-finite value(s) (NaN or inf); the model "
            "is unusable. Retrain it with `grasp-type-bench train`."
        )
    return arr


def _read_model(
    path: Path, arrays: Mapping[str, np.ndarray], key: str, grasp_type: GraspType | None
) -> TypeGraspModel:
    fields = {name: _model_array(path, arrays, f"model/{key}/{name}") for name in _FIELDS}
    k = fields["gmm_weights"].shape[0] if fields["gmm_weights"].ndim == 1 else -1
    for name, arr in fields.items():
        want = tuple(k if d == "K" else d for d in _SHAPES[name])
        if arr.shape != want or k < 1:
            raise ModelFileError(
                f"{path}: model array 'model/{key}/{name}' has shape {arr.shape}; expected "
                f"{tuple(_SHAPES[name])} with K >= 1 GMM components"
            )
    weights = fields["gmm_weights"]
    if np.any(weights <= 0) or abs(float(weights.sum()) - 1.0) > 1e-6:
        raise ModelFileError(
            f"{path}: 'model/{key}/gmm_weights' {weights.tolist()} are not positive weights "
            "summing to 1"
        )
    try:
        return TypeGraspModel(
            grasp_type=grasp_type,
            coef=fields["coef"],
            intercept=float(fields["intercept"]),
            gmm_weights=weights,
            gmm_means=fields["gmm_means"],
            gmm_covariances=fields["gmm_covariances"],
        )
    except np.linalg.LinAlgError:
        raise ModelFileError(
            f"{path}: 'model/{key}/gmm_covariances' are not positive definite"
        ) from None


def _pca_arrays(pca: VoxelPCA) -> dict[str, np.ndarray]:
    """The fitted VoxelPCA's public arrays (the same set its own ``save`` writes)."""
    return {
        "grid_shape": np.array(pca.grid_shape, dtype=np.int64),
        "components": np.asarray(pca.components),
        "mean": np.asarray(pca.mean),
        "explained_variance": np.asarray(pca.explained_variance),
        "explained_variance_ratio": np.asarray(pca.explained_variance_ratio),
        "singular_values": np.asarray(pca.singular_values),
        "noise_variance": np.array(pca.noise_variance),
        "n_samples": np.array(pca.n_samples, dtype=np.int64),
        "whiten": np.array(pca.whiten),
    }


_PCA_FLOATS = (
    "components",
    "mean",
    "explained_variance",
    "explained_variance_ratio",
    "singular_values",
    "noise_variance",
)


def _read_pca(path: Path, arrays: Mapping[str, np.ndarray]) -> VoxelPCA:
    from grasp_type_bench.perception.errors import PCAFileError
    from grasp_type_bench.perception.pca import VoxelPCA

    names = ("grid_shape", *(n for n in _PCA_FLOATS), "n_samples", "whiten")
    missing = [f"pca/{n}" for n in names if f"pca/{n}" not in arrays]
    if missing:
        raise ModelFileError(f"{path} is missing PCA array {missing[0]!r}")
    pca = {n: arrays[f"pca/{n}"] for n in names}
    for n in _PCA_FLOATS:
        if pca[n].dtype.kind != "f" or not np.isfinite(pca[n]).all():
            raise ModelFileError(
                f"{path}: PCA array 'pca/{n}' must hold finite floats (dtype {pca[n].dtype})"
            )
    shape, count = pca["grid_shape"], pca["n_samples"]
    if shape.dtype.kind not in "iu" or shape.ndim != 1 or np.any(shape < 1) or shape.size > 4:
        raise ModelFileError(f"{path}: PCA array 'pca/grid_shape' {shape.tolist()} is not a shape")
    if count.dtype.kind not in "iu" or count.shape != () or pca["whiten"].shape != ():
        raise ModelFileError(f"{path}: PCA arrays 'pca/n_samples'/'pca/whiten' are damaged")
    try:
        return VoxelPCA(
            components=pca["components"],
            mean=pca["mean"],
            explained_variance=pca["explained_variance"],
            explained_variance_ratio=pca["explained_variance_ratio"],
            singular_values=pca["singular_values"],
            noise_variance=float(pca["noise_variance"]),
            n_samples=int(count),
            whiten=bool(pca["whiten"]),
            grid_shape=tuple(int(s) for s in shape),
        )
    except (PCAFileError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{path}: damaged PCA arrays ({exc})") from None


def _read_config(path: Path, meta: Mapping[str, Any]) -> GraspModelConfig:
    try:
        return GraspModelConfig(**meta["config"])
    except (TypeError, ValueError) as exc:  # unknown field, or ConfigError (a ValueError)
        raise ModelFileError(f"{path} has a damaged {META_KEY!r}: bad 'config' ({exc})") from None


def load_models(path: str | Path, expected_protocol_hash: str | None = None) -> TrainedModels:
    """Read a model file written by :func:`save_models`.

    Every array is read and checked before anything is built: a truncated or corrupt file,
    damaged metadata, missing arrays, wrong shapes or dtypes and non-finite parameters are all a
    :class:`ModelFileError` naming the file and what is wrong.

    Args:
        path: The ``.npz`` model file.
        expected_protocol_hash: The protocol the models are about to be used under; when given
            it must equal the hash the training data was collected under.

    Raises:
        ModelNotFoundError: No file at ``path``.
        ModelFileError: Not a model file, damaged, or another schema version.
        ProtocolMismatchError: ``expected_protocol_hash`` differs from the model's.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelNotFoundError(
            f"no model file at {path}. Train one with `grasp-type-bench train --data DIR --out "
            f"{path}`."
        )
    arrays = _read_arrays(path)
    meta = _read_meta(path, arrays)
    trained_hash = str(meta["protocol_hash"])
    if expected_protocol_hash is not None and expected_protocol_hash != trained_hash:
        raise ProtocolMismatchError(
            f"model {path} was trained under protocol hash {trained_hash!r}, but protocol "
            f"hash {expected_protocol_hash!r} is in use; retrain it on data collected under "
            "this protocol (`grasp-type-bench train`)"
        )
    type_models = {
        parse_grasp_type(label): _read_model(path, arrays, label, parse_grasp_type(label))
        for label in meta["type_models"]
    }
    type_free = _read_model(path, arrays, TYPE_FREE_KEY, None)
    pca = _read_pca(path, arrays) if meta["has_pca"] else None
    return TrainedModels(
        type_models=type_models,
        type_free=type_free,
        pca=pca,
        config=_read_config(path, meta),
        protocol_hash=trained_hash,
        metadata=meta["metadata"],
    )
