"""Grasp data collection: the noisy heuristic in GraspType-v0, into resumable npz shards.

Each grasp type has its own stream of trials 0, 1, 2, ...; trial ``i`` of type ``t`` runs with
seed :func:`~grasp_type_bench.learning.collection_worker.trial_seed` ``(seed, t, i)`` (env reset,
heuristic reset, one noisy candidate), so its outcome depends only on ``(seed, t, i)``. Trials
run serially in this process (``workers=1``) or in ``workers`` processes (``spawn`` start
method; forking a process holding a GL context deadlocks EGL), each process keeping one env.

Output directory layout (append-only; every file is written to a temporary name and then
``os.replace``-d, so a killed run leaves only whole files):

- ``shard-NNNNNN.npz``: :class:`~grasp_type_bench.learning.dataset.GraspDataset` shards of the
  trials that executed a grasp (``load_dataset(DIR)`` reads them all).
- ``unplanned/shard-NNNNNN.npz``: trials whose depth image could not be segmented (failure
  reason ``segmentation_failed``): no grasp, no grid, so they are kept out of the training data
  but count as failed attempts.
- ``collection.json``: the manifest (schema, data protocol and its hash, sampler settings, seed,
  object ids). A resumed run must match it.

Rows are only written for a type's completed prefix of trial indices, so a run stopped by
``successes`` (each type stops after its K-th success) stores exactly the same rows whatever the
number of workers, and a resumed run skips every stored index.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.learning import collection_worker as worker
from grasp_type_bench.learning.dataset import GraspDataset
from grasp_type_bench.learning.errors import DatasetError

__all__ = [
    "COLLECTION_HEURISTIC",
    "MANIFEST_NAME",
    "UNPLANNED_SCHEMA",
    "CollectionConfig",
    "CollectionSummary",
    "TypeProgress",
    "collect",
    "stored_trials",
]

MANIFEST_NAME = "collection.json"
MANIFEST_SCHEMA = "grasp_type_bench.collection"
MANIFEST_SCHEMA_VERSION = 1
UNPLANNED_SCHEMA = "grasp_type_bench.unplanned_trials"
UNPLANNED_SCHEMA_VERSION = 1
_UNPLANNED_DIR = "unplanned"

#: Heuristic sampler settings ``grasp-type-bench collect`` uses unless given others: the
#: thumb rotated to 0.6 rad instead of its upper bound (measured, see docs/learning.md).
COLLECTION_HEURISTIC: dict[str, Any] = {"thumb_j0": 0.6}


@dataclass(frozen=True)
class CollectionConfig:
    """What to collect.

    Attributes:
        object_ids: Object ids the env draws from (uniformly per trial).
        grasp_types: Types to collect, each with its own trial stream.
        trials: Trials per type (the budget; with ``successes`` the most a type may use).
        successes: Stop a type at its K-th success (None: run all ``trials``).
        seed: Collection seed (per-trial seeds derive from it).
        workers: Processes (1: in this process).
        shard_size: Rows per shard file (a shard is also written when a run ends).
        heuristic: Keyword arguments of the heuristic sampler (``plan_noise`` is irrelevant:
            collection always samples with noise).
        env_kwargs: Further ``GraspType-v0`` keyword arguments (``spawn_region`` defaults to
            ``"train"``; ``arm=False`` selects ``GraspTypeFloating-v0``).
    """

    object_ids: tuple[str, ...]
    grasp_types: tuple[GraspType, ...] = (GraspType.PRECISION, GraspType.POWER)
    trials: int = 2000
    successes: int | None = None
    seed: int = 0
    workers: int = 1
    shard_size: int = 100
    heuristic: Mapping[str, Any] = field(default_factory=dict)
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        ids = tuple(str(o) for o in self.object_ids)
        if not ids:
            raise ConfigError("CollectionConfig.object_ids must name at least one object")
        types = tuple(dict.fromkeys(parse_grasp_type(t) for t in self.grasp_types))
        if not types:
            raise ConfigError("CollectionConfig.grasp_types must name at least one grasp type")
        for name in ("trials", "workers", "shard_size"):
            _positive_int(name, getattr(self, name))
        if self.successes is not None:
            _positive_int("successes", self.successes)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"CollectionConfig.seed must be an integer >= 0, got {self.seed!r}")
        env_kwargs = {"spawn_region": "train", **dict(self.env_kwargs)}
        for bad in ("object_set", "object_ids", "render_mode"):
            if bad in env_kwargs:
                raise ConfigError(f"CollectionConfig.env_kwargs must not set {bad!r}")
        object.__setattr__(self, "object_ids", ids)
        object.__setattr__(self, "grasp_types", types)
        object.__setattr__(self, "heuristic", dict(self.heuristic))
        object.__setattr__(self, "env_kwargs", env_kwargs)

    def worker_env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments each worker's env is made with."""
        return {**self.env_kwargs, "object_ids": list(self.object_ids)}

    def manifest(self) -> dict[str, Any]:
        """The manifest a directory collected with this config carries (budget excluded)."""
        return {
            "schema": MANIFEST_SCHEMA,
            "schema_version": MANIFEST_SCHEMA_VERSION,
            "protocol_hash": worker.data_protocol_hash(self.env_kwargs),
            "protocol": worker.data_protocol(self.env_kwargs),
            "seed": self.seed,
            "object_ids": list(self.object_ids),
            "heuristic": worker._jsonable(self.heuristic),
            "env_kwargs": worker._jsonable(self.env_kwargs),
            "seed_rule": "trial_seed(seed, type, i) = SeedSequence(seed, spawn_key=(type, i))"
            ".generate_state(1, uint64)[0]",
        }


def _positive_int(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"CollectionConfig.{name} must be a positive integer, got {value!r}")


@dataclass
class TypeProgress:
    """Running counts of one grasp type (stored and new trials together).

    Attributes:
        attempts: Trials done (segmentation failures included).
        successes: Successful trials.
        attempts_to_target: Trials, in index order, up to and including the K-th success
            (None until reached, or when no target was set).
    """

    attempts: int = 0
    successes: int = 0
    attempts_to_target: int | None = None

    @property
    def success_rate(self) -> float:
        """Successes / attempts (0 when nothing ran)."""
        return self.successes / self.attempts if self.attempts else 0.0


@dataclass(frozen=True)
class CollectionSummary:
    """Result of :func:`collect`.

    Attributes:
        out_dir: The collection directory.
        per_type: Progress per grasp type label.
        new_trials: Trials run by this call (the rest were already stored).
        protocol_hash: The data protocol hash stored with the data.
        failure_reasons: Count per failure reason over all stored trials (``none`` = success).
    """

    out_dir: Path
    per_type: dict[str, TypeProgress]
    new_trials: int
    protocol_hash: str
    failure_reasons: dict[str, int]


# ---------------------------------------------------------------------------------- storage
def _atomic_savez(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)  # type: ignore[arg-type]
    os.replace(tmp, path)


def _next_shard(directory: Path) -> int:
    names = [p.name for p in directory.glob("shard-*.npz") if not p.name.endswith(".tmp.npz")]
    return 1 + max((int(n[6:12]) for n in names), default=-1)


def _check_manifest(out_dir: Path, manifest: dict[str, Any]) -> None:
    path = out_dir / MANIFEST_NAME
    if not path.is_file():
        if any(out_dir.glob("shard-*.npz")):
            raise DatasetError(f"{out_dir} holds shards but no {MANIFEST_NAME}; not resumable")
        out_dir.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        os.replace(tmp, path)
        return
    stored = json.loads(path.read_text())
    diffs = [k for k in manifest if stored.get(k) != manifest[k]]
    if diffs:
        raise DatasetError(
            f"{out_dir} was collected with other settings ({', '.join(diffs)} differ); "
            f"resume with the same settings or collect into another directory"
        )


def stored_trials(out_dir: str | Path) -> list[dict[str, Any]]:
    """Light records (type, index, success, failure reason) of every trial stored in ``out_dir``."""
    out_dir = Path(out_dir)
    rows: list[dict[str, Any]] = []
    for directory in (out_dir, out_dir / _UNPLANNED_DIR):
        for path in sorted(directory.glob("shard-*.npz")):
            if path.name.endswith(".tmp.npz"):
                continue
            with np.load(path, allow_pickle=False) as data:
                success = data.get("label", None)
                types = data["planned_type"]
                index = data["extra/trial_index"]
                reasons = data["extra/failure_reason"]
                for j in range(len(types)):
                    rows.append(
                        {
                            "grasp_type": int(types[j]),
                            "index": int(index[j]),
                            "success": bool(success[j]) if success is not None else False,
                            "failure_reason": str(reasons[j]),
                        }
                    )
    return rows


def _write_rows(out_dir: Path, rows: list[dict[str, Any]], protocol_hash: str) -> None:
    rows = sorted(rows, key=lambda r: (r["grasp_type"], r["index"]))
    planned = [r for r in rows if r["planned"]]
    unplanned = [r for r in rows if not r["planned"]]
    common = ("object_id", "object_pose", "resting_index", "spawn_xy", "spawn_yaw")

    def extras(rs: list[dict[str, Any]]) -> dict[str, np.ndarray]:
        out = {
            "trial_index": np.array([r["index"] for r in rs], dtype=np.int64),
            "seed": np.array([r["seed"] for r in rs], dtype=np.uint64),
            "failure_reason": np.array([r["failure_reason"] for r in rs], dtype="<U32"),
        }
        for name in common:
            out[name] = np.array([r[name] for r in rs])
        out["object_id"] = out["object_id"].astype("<U128")
        return out

    if planned:
        ex = extras(planned)
        ex["lift_success"] = np.array([r["lift_success"] for r in planned], dtype=np.bool_)
        ex["type_match"] = np.array([r["type_match"] for r in planned], dtype=np.bool_)
        ex["face"] = np.array([r["face"] for r in planned], dtype="<U8")
        dataset = GraspDataset(
            theta=np.stack([r["theta"] for r in planned]),
            planned_type=np.array([r["grasp_type"] for r in planned], dtype=np.int64),
            executed_type=np.array([r["executed_type"] for r in planned], dtype=np.int64),
            label=np.array([r["success"] for r in planned], dtype=np.bool_),
            grids=np.stack([r["grid"] for r in planned]),
            protocol_hash=protocol_hash,
            extras=ex,
        )
        dataset.save(out_dir / f"shard-{_next_shard(out_dir):06d}.npz")
    if unplanned:
        directory = out_dir / _UNPLANNED_DIR
        arrays = {
            "schema": np.array(UNPLANNED_SCHEMA),
            "schema_version": np.array(UNPLANNED_SCHEMA_VERSION),
            "protocol_hash": np.array(protocol_hash),
            "planned_type": np.array([r["grasp_type"] for r in unplanned], dtype=np.int64),
            **{f"extra/{k}": v for k, v in extras(unplanned).items()},
        }
        _atomic_savez(directory / f"shard-{_next_shard(directory):06d}.npz", arrays)


# ---------------------------------------------------------------------------------- running
@contextmanager
def _single_threaded_children() -> Iterator[None]:
    """Put the worker thread variables (= 1) in the environment spawned children inherit."""
    saved = {k: os.environ.get(k) for k in worker.WORKER_THREAD_VARS}
    os.environ.update({k: "1" for k in worker.WORKER_THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class _Stream:
    """One grasp type's trial stream: what is stored, done, pending and when to stop."""

    def __init__(self, gtype: GraspType, config: CollectionConfig, stored: list[dict[str, Any]]):
        self.gtype = gtype
        self.seed = config.seed
        self.trials = config.trials
        self.target = config.successes
        mine = sorted(
            (r for r in stored if r["grasp_type"] == int(gtype)), key=lambda r: r["index"]
        )
        self.done: dict[int, bool] = {r["index"]: r["success"] for r in mine}  # index -> success
        self.next_index = 0
        self.frontier = 0  # every index below it is done
        self.stop_at: int | None = None  # last index to keep (K-th success), once known
        self._prefix_successes = 0  # successes among the indices below the frontier
        self._advance()

    def _advance(self) -> None:
        while self.frontier in self.done and self.stop_at is None:
            self._prefix_successes += self.done[self.frontier]
            if self.target is not None and self._prefix_successes >= self.target:
                self.stop_at = self.frontier
            self.frontier += 1

    def record(self, index: int, success: bool) -> None:
        self.done[index] = success
        self._advance()

    def finished(self) -> bool:
        return self.stop_at is not None or self.frontier >= self.trials

    def take(self) -> worker.TrialSpec | None:
        """The next trial to run, or None when nothing is left to submit."""
        while self.next_index < self.trials and self.stop_at is None:
            i = self.next_index
            self.next_index += 1
            if i not in self.done:
                return worker.TrialSpec(
                    int(self.gtype), i, worker.trial_seed(self.seed, self.gtype, i)
                )
        return None

    def keep_below(self) -> int:
        """Rows with a smaller index may be written (completed prefix, cut at the K-th success)."""
        return self.frontier if self.stop_at is None else self.stop_at + 1

    def progress(self) -> TypeProgress:
        kept = [i for i in self.done if self.stop_at is None or i <= self.stop_at]
        attempts_to = self.stop_at + 1 if self.stop_at is not None else None
        return TypeProgress(len(kept), sum(self.done[i] for i in kept), attempts_to)


ProgressFn = Callable[[dict[str, TypeProgress], int], None]


def collect(
    config: CollectionConfig, out_dir: str | Path, progress: ProgressFn | None = None
) -> CollectionSummary:
    """Run (or resume) a collection into ``out_dir``.

    Args:
        config: What to collect.
        out_dir: Collection directory (created; an existing one is resumed).
        progress: Called after every finished trial with the per-type progress and the number
            of new trials so far (the CLI's progress bar).

    Raises:
        DatasetError: ``out_dir`` was collected with other settings.
    """
    out_dir = Path(out_dir)
    manifest = config.manifest()
    _check_manifest(out_dir, manifest)
    phash = manifest["protocol_hash"]
    streams = {t: _Stream(t, config, stored_trials(out_dir)) for t in config.grasp_types}
    pending: list[dict[str, Any]] = []
    new = 0

    def specs() -> Iterator[worker.TrialSpec]:
        while True:  # round-robin over the types still running
            got = [s.take() for s in streams.values()]
            live = [g for g in got if g is not None]
            if not live:
                return
            yield from live

    def finish(record: dict[str, Any]) -> None:
        nonlocal new
        new += 1
        streams[GraspType(record["grasp_type"])].record(
            record["index"], bool(record.get("success"))
        )
        pending.append(record)
        keep = {int(t): s.keep_below() for t, s in streams.items()}
        if sum(r["index"] < keep[r["grasp_type"]] for r in pending) >= config.shard_size:
            flush()
        if progress is not None:
            progress({t.label: s.progress() for t, s in streams.items()}, new)

    def flush() -> None:
        keep = {int(t): s.keep_below() for t, s in streams.items()}
        out = [r for r in pending if r["index"] < keep[r["grasp_type"]]]
        if out:
            _write_rows(out_dir, out, phash)
        # Rows past a type's K-th success are dropped: a serial run never ran them.
        stop = {int(t): s.stop_at for t, s in streams.items()}
        pending[:] = [
            r
            for r in pending
            if r["index"] >= keep[r["grasp_type"]]
            and (stop[r["grasp_type"]] is None or r["index"] <= stop[r["grasp_type"]])
        ]

    gen = specs()
    try:
        if config.workers == 1:
            worker.init_worker(config.worker_env_kwargs(), config.heuristic)
            try:
                for spec in gen:
                    if streams[GraspType(spec.grasp_type)].finished():
                        continue
                    finish(worker.run_trial(spec))
            finally:
                worker.close_worker()
        else:
            _run_pool(config, gen, streams, finish)
    finally:
        flush()
    reasons: dict[str, int] = {}
    for row in stored_trials(out_dir):
        reasons[row["failure_reason"]] = reasons.get(row["failure_reason"], 0) + 1
    return CollectionSummary(
        out_dir=out_dir,
        per_type={t.label: s.progress() for t, s in streams.items()},
        new_trials=new,
        protocol_hash=phash,
        failure_reasons=dict(sorted(reasons.items())),
    )


def _run_pool(
    config: CollectionConfig,
    gen: Iterator[worker.TrialSpec],
    streams: Mapping[GraspType, _Stream],
    finish: Callable[[dict[str, Any]], None],
) -> None:
    with _single_threaded_children():
        pool = ProcessPoolExecutor(
            max_workers=config.workers,
            mp_context=get_context("spawn"),
            initializer=worker.init_worker,
            initargs=(config.worker_env_kwargs(), config.heuristic),
        )
    with pool:
        in_flight: set[Future[dict[str, Any]]] = set()
        exhausted = False
        while True:
            while not exhausted and len(in_flight) < 2 * config.workers:
                spec = next(gen, None)
                if spec is None:
                    exhausted = True
                elif not streams[GraspType(spec.grasp_type)].finished():
                    in_flight.add(pool.submit(worker.run_trial, spec))
            if not in_flight:
                return
            done, in_flight = wait(in_flight, return_when=FIRST_COMPLETED)
            for fut in done:
                finish(fut.result())


def collection_types(value: str) -> tuple[GraspType, ...]:
    """``"precision"``, ``"power"`` or ``"both"`` as grasp types."""
    if value == "both":
        return (GraspType.PRECISION, GraspType.POWER)
    return (parse_grasp_type(value),)


def summary_lines(summary: CollectionSummary, types: Sequence[GraspType]) -> list[str]:
    """Human-readable lines describing a finished collection (the CLI prints them)."""
    lines = []
    for t in types:
        p = summary.per_type[t.label]
        reached = (
            f", K-th success at attempt {p.attempts_to_target}"
            if p.attempts_to_target is not None
            else ""
        )
        lines.append(
            f"{t.label}: {p.attempts} attempts, {p.successes} successes "
            f"({100 * p.success_rate:.1f} %){reached}"
        )
    lines.append(
        "failure reasons: " + ", ".join(f"{k} {v}" for k, v in summary.failure_reasons.items())
    )
    lines.append(f"protocol hash {summary.protocol_hash}; data in {summary.out_dir}")
    return lines
