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
- ``unplanned/shard-NNNNNN.npz``: trials that executed no grasp: the depth image could not be
  segmented (``segmentation_failed``) or ``env.reset`` raised because the object did not
  settle (``reset_failed``). No grasp, no grid, so they are kept out of the training data but
  count as failed attempts.
- ``collection.json``: the manifest (schema, data protocol and its hash, sampler settings, seed,
  object ids). A resumed run must match it.

Rows are only written for a type's completed prefix of trial indices, so a run stopped by
``successes`` (each type stops after its K-th success) stores exactly the same rows whatever the
number of workers, and a resumed run skips every stored index.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from grasp_type_bench._atomic import lock_directory
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.learning import collection_worker as worker
from grasp_type_bench.learning.collection_store import (
    MANIFEST_NAME,
    MANIFEST_SCHEMA,
    MANIFEST_SCHEMA_VERSION,
    UNPLANNED_SCHEMA,
    check_manifest,
    stored_trials,
    write_rows,
)
from grasp_type_bench.learning.errors import DatasetError

__all__ = [
    "COLLECTION_HEURISTIC",
    "MANIFEST_NAME",
    "UNPLANNED_SCHEMA",
    "CollectionConfig",
    "CollectionSummary",
    "TypeProgress",
    "collect",
    "collection_types",
    "stored_trials",
    "summary_lines",
]


#: Heuristic sampler settings ``grasp-type-bench collect`` uses unless given others: grasps
#: sampled around the perceived points (``sampler="cloud"``: the proposals the learned planners
#: rank, so the models learn where they will be asked), each checked against the perceived scene
#: before it runs (docs/learning.md). ``{"sampler": "faces"}`` gives the feasible heuristic's
#: noisy box-face grasps (the bundled models up to planners 1.2.0), ``{"rule": "paper"}`` the
#: paper's literal sampler.
COLLECTION_HEURISTIC: dict[str, Any] = {"sampler": "cloud"}
#: Held by a running collection: a second ``collect`` into the directory is refused (two
#: writers would store every trial twice).
_LOCK_FILE = ".collect.lock"


@dataclass(frozen=True)
class CollectionConfig:
    """What to collect.

    Attributes:
        object_ids: Object ids the env draws from (uniformly per trial).
        grasp_types: Types to collect, each with its own trial stream.
        trials: Trials per type (the budget; with ``successes`` the most a type may use).
        successes: Stop a type at its K-th success (None: run all ``trials``).
        failures: With ``successes``, stop a type only once it also has this many failed
            grasps (trials that executed a grasp and failed), so that the training set's
            failures are there too (``train``: k successes and 2k failures per type).
        seed: Collection seed (per-trial seeds derive from it).
        workers: Processes (1: in this process).
        shard_size: Rows per shard file (a shard is also written when a run ends).
        heuristic: Keyword arguments of the heuristic sampler (``plan_noise`` is irrelevant:
            collection always samples with noise).
        env_kwargs: Further ``GraspType-v0`` keyword arguments (``spawn_region`` defaults to
            ``"train"``; ``arm=False`` selects ``GraspTypeFloating-v0``).
        trial_indices: Per grasp type label, the exact trial indices to run (re-running chosen
            trials of a collection, e.g. known successes) instead of ``0 .. trials-1``.
    """

    object_ids: tuple[str, ...]
    grasp_types: tuple[GraspType, ...] = (GraspType.PRECISION, GraspType.POWER)
    trials: int = 5000
    successes: int | None = None
    failures: int | None = None
    seed: int = 0
    workers: int = 1
    shard_size: int = 100
    heuristic: Mapping[str, Any] = field(default_factory=dict)
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    trial_indices: Mapping[str, Sequence[int]] | None = None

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
        if self.failures is not None:
            _positive_int("failures", self.failures)
            if self.successes is None:
                raise ConfigError("CollectionConfig.failures needs successes (a stop rule)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"CollectionConfig.seed must be an integer >= 0, got {self.seed!r}")
        env_kwargs = {"spawn_region": "train", **dict(self.env_kwargs)}
        for bad in ("object_set", "object_ids", "render_mode", "final_observation"):
            if bad in env_kwargs:
                raise ConfigError(f"CollectionConfig.env_kwargs must not set {bad!r}")
        object.__setattr__(self, "object_ids", ids)
        object.__setattr__(self, "grasp_types", types)
        from grasp_type_bench.planners.heuristic_config import HeuristicConfig

        # Invalid sampler options fail here, not later in a worker process.
        HeuristicConfig.from_kwargs(**dict(self.heuristic))
        object.__setattr__(self, "heuristic", dict(self.heuristic))
        object.__setattr__(self, "env_kwargs", env_kwargs)
        if self.trial_indices is not None:
            chosen = {}
            for label, indices in self.trial_indices.items():
                idx = sorted({int(i) for i in indices})
                if not idx or idx[0] < 0:
                    raise ConfigError(
                        f"CollectionConfig.trial_indices[{label!r}] must be non-empty indices "
                        f">= 0, got {indices!r}"
                    )
                chosen[parse_grasp_type(label).label] = tuple(idx)
            object.__setattr__(self, "trial_indices", chosen)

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
            "heuristic": worker.jsonable(self.heuristic),
            "env_kwargs": worker.jsonable(self.env_kwargs),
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
    """One grasp type's trial stream: what is stored, done, pending and when to stop.

    The stream runs the trial indices ``order`` (``0 .. trials-1``, or the configured
    ``trial_indices``) in that order; ``pos`` is the completed prefix of ``order``.
    """

    def __init__(self, gtype: GraspType, config: CollectionConfig, stored: list[dict[str, Any]]):
        self.gtype = gtype
        self.seed = config.seed
        explicit = (config.trial_indices or {}).get(gtype.label)
        self.order: Sequence[int] = range(config.trials) if explicit is None else explicit
        self.target = config.successes
        self.failure_target = config.failures or 0
        mine = [r for r in stored if r["grasp_type"] == int(gtype)]
        # index -> success, and the indices whose trial executed a grasp
        self.done: dict[int, bool] = {r["index"]: r["success"] for r in mine}
        self.planned: set[int] = {r["index"] for r in mine if r.get("planned", True)}
        self.next_pos = 0  # next position of ``order`` to submit
        self.pos = 0  # every trial of order[:pos] is done
        self.stop_pos: int | None = None  # position of the K-th success, once known
        self._prefix_successes = 0  # successes in order[:pos]
        self._prefix_failures = 0  # failed grasps in order[:pos]
        self._advance()

    def _advance(self) -> None:
        while self.pos < len(self.order) and self.stop_pos is None:
            index = self.order[self.pos]
            if index not in self.done:
                return
            self._prefix_successes += self.done[index]
            self._prefix_failures += index in self.planned and not self.done[index]
            if (
                self.target is not None
                and self._prefix_successes >= self.target
                and self._prefix_failures >= self.failure_target
            ):
                self.stop_pos = self.pos
            self.pos += 1

    def record(self, index: int, success: bool, planned: bool = True) -> None:
        self.done[index] = success
        if planned:
            self.planned.add(index)
        self._advance()

    def finished(self) -> bool:
        return self.stop_pos is not None or self.pos >= len(self.order)

    def take(self) -> worker.TrialSpec | None:
        """The next trial to run, or None when nothing is left to submit."""
        while self.next_pos < len(self.order) and self.stop_pos is None:
            i = int(self.order[self.next_pos])
            self.next_pos += 1
            if i not in self.done:
                return worker.TrialSpec(
                    int(self.gtype), i, worker.trial_seed(self.seed, self.gtype, i)
                )
        return None

    def writable(self, index: int) -> bool:
        """Whether a finished trial may be written: in the completed prefix, not past the K-th
        success (positions are index order, so this compares indices)."""
        last = self.stop_pos if self.stop_pos is not None else self.pos - 1
        return last >= 0 and index <= self.order[last]

    def discarded(self, index: int) -> bool:
        """Whether a finished trial lies past the K-th success (a serial run never ran it)."""
        return self.stop_pos is not None and index > self.order[self.stop_pos]

    def progress(self) -> TypeProgress:
        kept = [i for i in self.done if not self.discarded(i)]
        attempts_to = self.stop_pos + 1 if self.stop_pos is not None else None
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
        DatasetError: ``out_dir`` was collected with other settings, or another collection is
            writing to it.
    """
    out_dir = Path(out_dir)
    manifest = config.manifest()
    check_manifest(out_dir, manifest)
    lock = lock_directory(
        out_dir,
        _LOCK_FILE,
        DatasetError(
            f"{out_dir} is being written by another grasp-type-bench collect; wait for it to "
            "finish or collect into another directory"
        ),
    )
    try:
        return _collect(config, out_dir, manifest, progress)
    finally:
        lock.close()


def _collect(
    config: CollectionConfig,
    out_dir: Path,
    manifest: dict[str, Any],
    progress: ProgressFn | None,
) -> CollectionSummary:
    phash = manifest["protocol_hash"]
    executed_under = worker.without_spawn_region(manifest["protocol"])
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
            record["index"], bool(record.get("success")), bool(record.get("planned", True))
        )
        pending.append(record)
        if sum(_stream(r).writable(r["index"]) for r in pending) >= config.shard_size:
            flush()
        if progress is not None:
            progress({t.label: s.progress() for t, s in streams.items()}, new)

    def _stream(record: dict[str, Any]) -> _Stream:
        return streams[GraspType(record["grasp_type"])]

    def flush() -> None:
        out = [r for r in pending if _stream(r).writable(r["index"])]
        if out:
            write_rows(out_dir, out, phash, executed_under)
        # Rows past a type's K-th success are dropped: a serial run never ran them.
        pending[:] = [
            r
            for r in pending
            if not _stream(r).writable(r["index"]) and not _stream(r).discarded(r["index"])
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
