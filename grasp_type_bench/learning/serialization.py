"""Model files: one ``.npz`` holding a complete planner model, never pickled.

Layout (schema ``grasp_type_bench.grasp_model``, version :data:`MODEL_SCHEMA_VERSION`):

- ``meta.json``: a 0-d string array holding JSON: schema name and version, the protocol hash the
  training data was collected under, the training config, provenance metadata, the model keys.
- ``model/<key>/{coef, intercept, gmm_weights, gmm_means, gmm_covariances}`` for each model, where
  ``<key>`` is a grasp type label (``precision``, ``power``) or ``type_free``.
- ``pca/<name>``: the fitted ``VoxelPCA`` arrays, the same set its own ``save`` writes (absent
  for feature-trained models).

Loading rebuilds every object from these arrays with ``allow_pickle=False``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from grasp_type_bench._atomic import atomic_file
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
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


def _read_meta(path: Path, data: Any) -> dict[str, Any]:
    if META_KEY not in data.files:
        raise ModelFileError(f"{path} is not a grasp-type-bench model file (no {META_KEY!r} entry)")
    meta: dict[str, Any] = json.loads(str(data[META_KEY]))
    if meta.get("schema") != MODEL_SCHEMA:
        raise ModelFileError(
            f"{path} is not a grasp-type-bench model file (schema {meta.get('schema')!r}, "
            f"expected {MODEL_SCHEMA!r})"
        )
    version = meta.get("schema_version")
    if version != MODEL_SCHEMA_VERSION:
        raise ModelFileError(
            f"{path} has model schema version {version!r}; this grasp-type-bench reads version "
            f"{MODEL_SCHEMA_VERSION}. Retrain the model with `grasp-type-bench train`."
        )
    return meta


def _read_model(data: Any, key: str, grasp_type: GraspType | None) -> TypeGraspModel:
    return TypeGraspModel(
        grasp_type=grasp_type,
        coef=data[f"model/{key}/coef"],
        intercept=float(data[f"model/{key}/intercept"]),
        gmm_weights=data[f"model/{key}/gmm_weights"],
        gmm_means=data[f"model/{key}/gmm_means"],
        gmm_covariances=data[f"model/{key}/gmm_covariances"],
    )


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


def _read_pca(path: Path, data: Any) -> VoxelPCA:
    from grasp_type_bench.perception.pca import VoxelPCA

    try:
        return VoxelPCA(
            components=data["pca/components"],
            mean=data["pca/mean"],
            explained_variance=data["pca/explained_variance"],
            explained_variance_ratio=data["pca/explained_variance_ratio"],
            singular_values=data["pca/singular_values"],
            noise_variance=float(data["pca/noise_variance"]),
            n_samples=int(data["pca/n_samples"]),
            whiten=bool(data["pca/whiten"]),
            grid_shape=tuple(int(s) for s in data["pca/grid_shape"]),
        )
    except KeyError as exc:
        raise ModelFileError(f"{path} is missing PCA array {exc}") from None


def load_models(path: str | Path, expected_protocol_hash: str | None = None) -> TrainedModels:
    """Read a model file written by :func:`save_models`.

    Args:
        path: The ``.npz`` model file.
        expected_protocol_hash: The protocol the models are about to be used under; when given
            it must equal the hash the training data was collected under.

    Raises:
        ModelNotFoundError: No file at ``path``.
        ModelFileError: Not a model file, or another schema version.
        ProtocolMismatchError: ``expected_protocol_hash`` differs from the model's.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelNotFoundError(
            f"no model file at {path}. Train one with `grasp-type-bench train --data DIR --out "
            f"{path}`."
        )
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ModelFileError(f"{path} is not a grasp-type-bench model file: {exc}") from None
    with data:
        meta = _read_meta(path, data)
        trained_hash = str(meta["protocol_hash"])
        if expected_protocol_hash is not None and expected_protocol_hash != trained_hash:
            raise ProtocolMismatchError(
                f"model {path} was trained under protocol hash {trained_hash!r}, but protocol "
                f"hash {expected_protocol_hash!r} is in use; retrain it on data collected under "
                "this protocol (`grasp-type-bench train`)"
            )
        try:
            type_models = {
                parse_grasp_type(label): _read_model(data, label, parse_grasp_type(label))
                for label in meta["type_models"]
            }
            type_free = _read_model(data, TYPE_FREE_KEY, None)
        except KeyError as exc:
            raise ModelFileError(f"{path} is missing model array {exc}") from None
        pca = _read_pca(path, data) if meta["has_pca"] else None
        return TrainedModels(
            type_models=type_models,
            type_free=type_free,
            pca=pca,
            config=GraspModelConfig(**meta["config"]),
            protocol_hash=trained_hash,
            metadata=meta["metadata"],
        )
