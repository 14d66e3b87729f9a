"""Grasp datasets as plain arrays, their npz file format and the paper's training-set composition.

A :class:`GraspDataset` holds one row per grasp trial: the 14-D configuration theta in the object
frame, the planned and executed grasp types, the success label, and the visual input as either
15-D features o' (already PCA-reduced) or raw 20^3 occupancy grids (PCA fit at training time), or
both. Any further per-trial arrays (object id, pose, seed, failure reason ...) ride along in
``extras``. Files are ``.npz`` with a schema name and version; nothing is pickled.

A dataset also carries, when its collector recorded it, the *execution protocol* of its trials
(env, arm, physics, camera and trial settings, without the spawn region:
:func:`~grasp_type_bench.learning.collection_worker.execution_protocol`), so that a model trained
on it, through the CLI or the Python API, knows which envs it is valid in.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from grasp_type_bench._atomic import atomic_file, is_temp_file
from grasp_type_bench.configs import canonical_json
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.learning.errors import DatasetError, InsufficientDataError

__all__ = [
    "DATASET_SCHEMA",
    "DATASET_SCHEMA_VERSION",
    "FEATURE_DIM",
    "GRID_SHAPE",
    "NO_TYPE",
    "THETA_DIM",
    "GraspDataset",
    "compose_training_set",
    "load_dataset",
]

DATASET_SCHEMA = "grasp_type_bench.grasp_dataset"
DATASET_SCHEMA_VERSION = 1
#: Grasp configuration: object-frame palm pose (xyz, rpy) + 8 preshape joints (paper Sec. III).
THETA_DIM = 14
#: Visual features o' after PCA (paper Sec. III-B).
FEATURE_DIM = 15
#: Occupancy grid: 20^3 voxels of 1 cm (paper Sec. III-B).
GRID_SHAPE = (20, 20, 20)
#: ``executed_type`` code of a trial whose executed grasp matched no type (e.g. the object fell).
NO_TYPE = -1

_CORE = ("theta", "planned_type", "executed_type", "label")
_EXTRA_PREFIX = "extra/"


def _as_2d(name: str, value: np.ndarray, width: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise DatasetError(f"{name} must have shape (N, {width}); got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DatasetError(f"{name} contains non-finite values")
    return arr


@dataclass(frozen=True, eq=False)
class GraspDataset:
    """Per-trial grasp data, one row per trial (N rows).

    Attributes:
        theta: (N, 14) float64 grasp configurations in the object frame [m, rad].
        planned_type: (N,) int64 :class:`GraspType` codes the grasp was planned and executed with.
        executed_type: (N,) int64 type codes recognised from contacts, or ``NO_TYPE`` (-1).
        label: (N,) bool success (lift AND executed type == planned type, paper Sec. IV-B).
        features: (N, 15) float64 visual features o', or None when only grids are stored.
        grids: (N, 20, 20, 20) bool occupancy grids, or None when only features are stored.
        protocol_hash: Hash of the collection protocol the trials ran under ("" if unknown).
        extras: Further per-trial arrays, each with N rows (no object dtype).
        execution_protocol: The trials' execution protocol (a JSON-serialisable dict), or None
            when unknown (datasets written before it was recorded, or built by hand). Stored in
            the file as canonical JSON under ``execution_protocol`` (an optional key of schema
            version 1).
    """

    theta: np.ndarray
    planned_type: np.ndarray
    executed_type: np.ndarray
    label: np.ndarray
    features: np.ndarray | None = None
    grids: np.ndarray | None = None
    protocol_hash: str = ""
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)
    execution_protocol: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        theta = _as_2d("theta", self.theta, THETA_DIM)
        n = theta.shape[0]
        valid_types = {t.value for t in GraspType}
        columns: dict[str, np.ndarray] = {}
        for name in ("planned_type", "executed_type", "label"):
            arr = np.asarray(getattr(self, name))
            if arr.shape != (n,):
                raise DatasetError(f"{name} must have shape ({n},) like theta; got {arr.shape}")
            columns[name] = arr
        planned = columns["planned_type"].astype(np.int64)
        if not set(np.unique(planned).tolist()) <= valid_types:
            raise DatasetError(
                f"planned_type holds codes {sorted(set(planned.tolist()) - valid_types)} "
                f"that are not grasp types; valid: {sorted(valid_types)}"
            )
        executed = columns["executed_type"].astype(np.int64)
        if not set(np.unique(executed).tolist()) <= valid_types | {NO_TYPE}:
            raise DatasetError(
                f"executed_type must hold grasp type codes {sorted(valid_types)} or {NO_TYPE}"
            )
        label = columns["label"]
        if label.dtype != np.bool_ and not np.isin(label, (0, 1)).all():
            raise DatasetError("label must be boolean (or 0/1)")
        features = None if self.features is None else _as_2d("features", self.features, FEATURE_DIM)
        grids = None
        if self.grids is not None:
            grids = np.asarray(self.grids).astype(np.bool_, copy=False)
            if grids.shape != (n, *GRID_SHAPE):
                raise DatasetError(f"grids must have shape ({n}, 20, 20, 20); got {grids.shape}")
        if features is None and grids is None:
            raise DatasetError("a grasp dataset needs features (N, 15) or grids (N, 20, 20, 20)")
        if features is not None and features.shape[0] != n:
            raise DatasetError(f"features has {features.shape[0]} rows, theta has {n}")
        extras = {}
        for key, value in self.extras.items():
            arr = np.asarray(value)
            if arr.dtype == object or arr.ndim == 0 or arr.shape[0] != n:
                raise DatasetError(
                    f"extra array {key!r} must be a non-object array with {n} rows; "
                    f"got dtype {arr.dtype}, shape {arr.shape}"
                )
            extras[str(key)] = arr
        object.__setattr__(self, "theta", theta)
        object.__setattr__(self, "planned_type", planned)
        object.__setattr__(self, "executed_type", executed)
        object.__setattr__(self, "label", label.astype(np.bool_))
        object.__setattr__(self, "features", features)
        object.__setattr__(self, "grids", grids)
        object.__setattr__(self, "protocol_hash", str(self.protocol_hash))
        object.__setattr__(self, "extras", extras)
        if self.execution_protocol is not None:
            if not isinstance(self.execution_protocol, Mapping):
                raise DatasetError(
                    "execution_protocol must be a dict of env settings or None; got "
                    f"{type(self.execution_protocol).__name__}"
                )
            try:  # a canonical, JSON-clean copy (so save/load round-trips it exactly)
                canonical = json.loads(canonical_json(self.execution_protocol))
            except (TypeError, ValueError) as exc:
                raise DatasetError(f"execution_protocol is not JSON-serialisable: {exc}") from None
            object.__setattr__(self, "execution_protocol", canonical)

    def __len__(self) -> int:
        return int(self.theta.shape[0])

    def subset(self, indices: Sequence[int] | np.ndarray) -> GraspDataset:
        """The rows ``indices`` (in that order) as a new dataset."""
        idx = np.asarray(indices, dtype=np.int64)
        return GraspDataset(
            theta=self.theta[idx],
            planned_type=self.planned_type[idx],
            executed_type=self.executed_type[idx],
            label=self.label[idx],
            features=None if self.features is None else self.features[idx],
            grids=None if self.grids is None else self.grids[idx],
            protocol_hash=self.protocol_hash,
            extras={k: v[idx] for k, v in self.extras.items()},
            execution_protocol=self.execution_protocol,
        )

    def counts(self, grasp_type: GraspType) -> tuple[int, int]:
        """(successes, failures) among the trials planned with ``grasp_type``."""
        mine = self.planned_type == int(grasp_type)
        return int(np.sum(mine & self.label)), int(np.sum(mine & ~self.label))

    @classmethod
    def concatenate(cls, datasets: Iterable[GraspDataset]) -> GraspDataset:
        """Rows of several datasets in order; they must agree on protocol hash and arrays.

        The execution protocol is kept when the parts that record one agree (parts that record
        none, older files, do not count); parts that disagree raise :class:`DatasetError`.
        """
        parts = list(datasets)
        if not parts:
            raise DatasetError("cannot concatenate zero datasets")
        first = parts[0]
        for p in parts[1:]:
            if p.protocol_hash != first.protocol_hash:
                raise DatasetError(
                    f"datasets were collected under different protocols: "
                    f"{first.protocol_hash!r} and {p.protocol_hash!r}"
                )
            if (
                (p.features is None) != (first.features is None)
                or (p.grids is None) != (first.grids is None)
                or set(p.extras) != set(first.extras)
            ):
                raise DatasetError("datasets to concatenate must hold the same arrays")
        recorded = [p.execution_protocol for p in parts if p.execution_protocol is not None]
        if any(r != recorded[0] for r in recorded[1:]):
            raise DatasetError(
                "datasets to concatenate record different execution protocols (env settings) "
                f"under the same protocol hash {first.protocol_hash!r}"
            )

        def cat(get: str) -> np.ndarray:
            return np.concatenate([getattr(p, get) for p in parts])

        return cls(
            theta=cat("theta"),
            planned_type=cat("planned_type"),
            executed_type=cat("executed_type"),
            label=cat("label"),
            features=None if first.features is None else cat("features"),
            grids=None if first.grids is None else cat("grids"),
            protocol_hash=first.protocol_hash,
            extras={k: np.concatenate([p.extras[k] for p in parts]) for k in first.extras},
            execution_protocol=recorded[0] if recorded else None,
        )

    def save(self, path: str | Path) -> Path:
        """Write the dataset to ``path`` (``.npz``, compressed); returns the path written."""
        path = Path(path)
        arrays: dict[str, np.ndarray] = {
            "schema": np.array(DATASET_SCHEMA),
            "schema_version": np.array(DATASET_SCHEMA_VERSION),
            "protocol_hash": np.array(self.protocol_hash),
            **{name: getattr(self, name) for name in _CORE},
        }
        if self.features is not None:
            arrays["features"] = self.features
        if self.grids is not None:
            arrays["grids"] = self.grids
        if self.execution_protocol is not None:
            arrays["execution_protocol"] = np.array(canonical_json(self.execution_protocol))
        arrays.update({_EXTRA_PREFIX + k: v for k, v in self.extras.items()})
        with atomic_file(path) as fh:
            np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
        return path

    @classmethod
    def load(cls, path: str | Path) -> GraspDataset:
        """Read one dataset file written by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise DatasetError(f"no grasp dataset file at {path}")
        with np.load(path, allow_pickle=False) as data:
            schema = str(data["schema"]) if "schema" in data else None
            if schema != DATASET_SCHEMA:
                raise DatasetError(
                    f"{path} is not a grasp dataset file (schema {schema!r}, "
                    f"expected {DATASET_SCHEMA!r})"
                )
            version = int(data["schema_version"])
            if version != DATASET_SCHEMA_VERSION:
                raise DatasetError(
                    f"{path} has dataset schema version {version}; this grasp-type-bench reads "
                    f"version {DATASET_SCHEMA_VERSION}"
                )
            return cls(
                theta=data["theta"],
                planned_type=data["planned_type"],
                executed_type=data["executed_type"],
                label=data["label"],
                features=data.get("features", None),
                grids=data.get("grids", None),
                protocol_hash=str(data["protocol_hash"]),
                extras={
                    k[len(_EXTRA_PREFIX) :]: data[k]
                    for k in data.files
                    if k.startswith(_EXTRA_PREFIX)
                },
                execution_protocol=(
                    json.loads(str(data["execution_protocol"]))
                    if "execution_protocol" in data.files
                    else None
                ),
            )


def load_dataset(path: str | Path) -> GraspDataset:
    """Load a dataset file, or every ``*.npz`` shard in a directory (sorted by name) as one.

    Args:
        path: A ``.npz`` file written by :meth:`GraspDataset.save`, or a directory of them.
    """
    path = Path(path)
    if path.is_dir():
        shards = sorted(p for p in path.glob("*.npz") if not is_temp_file(p))
        if not shards:
            raise DatasetError(f"no grasp dataset shards (*.npz) in directory {path}")
        loaded = [GraspDataset.load(p) for p in shards]
        _refuse_repeated_trials(loaded, shards)
        return GraspDataset.concatenate(loaded)
    return GraspDataset.load(path)


def _refuse_repeated_trials(parts: Sequence[GraspDataset], shards: Sequence[Path]) -> None:
    """A collection stores each (type, trial index) once; shards that repeat one (two
    collections written into one directory at once, or copied shards) would weigh those
    trials twice in training.

    Raises:
        DatasetError: Naming the first repeated trial and the two shards holding it.
    """
    seen: dict[tuple[int, int], Path] = {}
    for part, shard in zip(parts, shards, strict=True):
        index = part.extras.get("trial_index")
        if index is None:
            continue  # not a collection shard (a dataset saved by hand): nothing to match
        note_trials(seen, part.planned_type, index, shard)


def note_trials(seen: dict[tuple[int, int], Path], types: Any, indices: Any, shard: Path) -> None:
    """Add the (type, trial index) pairs of ``shard`` to ``seen`` (pair -> first shard).

    Raises:
        DatasetError: A pair is already stored in another shard, naming both.
    """
    for gtype, i in zip(np.asarray(types).tolist(), np.asarray(indices).tolist(), strict=True):
        first = seen.setdefault((int(gtype), int(i)), shard)
        if first != shard:
            where = (
                f"{first.name} and {shard.name} of {shard.parent}"
                if first.parent == shard.parent
                else f"{first} and {shard}"
            )
            raise DatasetError(
                f"trial {int(i)} of type {int(gtype)} is stored twice, in {where}: a collection "
                "stores each trial once (were two collections written into this directory at "
                "once?); remove the repeated shards"
            )


def compose_training_set(
    dataset: GraspDataset,
    k: int = 20,
    failure_ratio: int = 2,
    seed: int = 0,
    grasp_types: Sequence[GraspType | str | int] | None = None,
) -> GraspDataset:
    """The paper's training set: per type, k random successes and ``failure_ratio * k`` failures.

    Rows come out grouped by type (in ``grasp_types`` order), successes first; the source row of
    each is kept in ``extras["source_index"]``. Selection is seeded and does not depend on the
    order of types. Paper Sec. IV-A: k = 20, 40 failures per type, 120 samples in all.

    Raises:
        InsufficientDataError: Some type has too few successes or failures (all shortfalls named).
    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise InsufficientDataError(f"k must be a positive integer; got {k!r}")
    if isinstance(failure_ratio, bool) or not isinstance(failure_ratio, int) or failure_ratio < 1:
        raise InsufficientDataError(
            f"failure_ratio must be a positive integer; got {failure_ratio!r}"
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InsufficientDataError(f"seed must be a non-negative integer; got {seed!r}")
    types = list(GraspType) if grasp_types is None else [parse_grasp_type(t) for t in grasp_types]
    shortfalls = []
    for t in types:
        n_succ, n_fail = dataset.counts(t)
        if n_succ < k or n_fail < failure_ratio * k:
            shortfalls.append(
                f"{t.label}: need {k} successes and {failure_ratio * k} failures, "
                f"have {n_succ} successes and {n_fail} failures"
            )
    if shortfalls:
        raise InsufficientDataError(
            "not enough data to compose the training set (" + "; ".join(shortfalls) + "). "
            "Collect more trials or lower k."
        )
    chosen = []
    for t in types:
        # One generator per type so each type's pick is independent of the others.
        rng = np.random.default_rng([seed, int(t)])
        mine = dataset.planned_type == int(t)
        succ = np.flatnonzero(mine & dataset.label)
        fail = np.flatnonzero(mine & ~dataset.label)
        chosen.append(np.sort(rng.choice(succ, size=k, replace=False)))
        chosen.append(np.sort(rng.choice(fail, size=failure_ratio * k, replace=False)))
    indices = np.concatenate(chosen)
    subset = dataset.subset(indices)
    return dataclasses.replace(subset, extras={**subset.extras, "source_index": indices})
