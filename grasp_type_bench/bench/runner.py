"""The benchmark runner: enumerate trials, skip the done ones, run the rest, store each result.

A *task* is the JSON-serialisable dict a trial function receives (:func:`make_task`). Tasks of
the same ``(object_id, pose_index)`` are grouped into one chunk that runs in one worker, so the
trial function renders and perceives that pose once for every planner and type (a per-worker
cache in the trial function). Before enumerating, the runner computes every planner's identity
(:mod:`.identity`), which goes into each task and record; a results directory holding a planner's
trials under another identity is refused before any work (or, with ``rerun_changed``, those
trials are set aside and run again). With the real trial function, dataset meshes are prepared
(decomposed on first use) on the workers before the trials (:mod:`.prepare`). Results are written
by this process, one fsync'd line per trial, as trials finish; an interrupted run resumes by
skipping the keys already stored.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from grasp_type_bench.bench._worker import TrialFn, resolve_trial_fn
from grasp_type_bench.bench.backends import LocalPool, default_workers, iter_chunk_results
from grasp_type_bench.bench.errors import BenchmarkRunError, RecordSchemaError
from grasp_type_bench.bench.identity import PlannerIdentity, identity_fn_for
from grasp_type_bench.bench.progress import RunProgress
from grasp_type_bench.bench.protocol import BenchmarkProtocol, get_protocol
from grasp_type_bench.bench.records import TrialKey, TrialRecord
from grasp_type_bench.bench.store import RESULTS_FILE, ResultStore
from grasp_type_bench.errors import ConfigError

__all__ = [
    "DEFAULT_OBJECT_RESOLVER",
    "DEFAULT_TRIAL_FN",
    "TASK_VERSION",
    "RunSummary",
    "enumerate_tasks",
    "group_tasks",
    "make_task",
    "resolve_object_ids",
    "run_benchmark",
    "task_key",
]

#: The real trial: renders, plans and executes in the env (written by the env stage).
DEFAULT_TRIAL_FN = "grasp_type_bench.bench.trial:run_trial"
#: Resolves a protocol's ``object_set`` name to object ids (the objects stage's sets plus the
#: benchmark's run-time sets such as ``ycb-all``).
DEFAULT_OBJECT_RESOLVER = "grasp_type_bench.bench.object_sets:resolve_object_set"
#: Version of the task dict layout (2: ``planner_identity``).
TASK_VERSION = 2

ObjectResolver = Callable[[str], Sequence[str]]


@dataclass(frozen=True)
class RunSummary:
    """What :func:`run_benchmark` did.

    Attributes:
        out_dir: The results directory.
        results_path: The JSONL results file.
        protocol_hash: Hash of the protocol run.
        n_tasks: Trials the selection asked for.
        n_skipped: Of those, already stored before this run (resumed).
        n_run: Trials run and stored by this run.
        recovered_torn_bytes: Bytes of a torn last line dropped on opening (0 when clean).
        wall_time_s: Duration of the run [s].
        identities: The identity of every planner run.
        superseded: Trials set aside per planner (``rerun_changed``).
        prepared: Objects loaded in the prepare phase, with ``"hit"`` or ``"miss"`` (decomposed).
    """

    out_dir: Path
    results_path: Path
    protocol_hash: str
    n_tasks: int
    n_skipped: int
    n_run: int
    recovered_torn_bytes: int
    wall_time_s: float
    identities: dict[str, PlannerIdentity] = field(default_factory=dict)
    superseded: dict[str, int] = field(default_factory=dict)
    prepared: dict[str, str] = field(default_factory=dict)


def resolve_object_ids(
    protocol: BenchmarkProtocol, resolver: ObjectResolver | str | None = None
) -> tuple[str, ...]:
    """The protocol's object ids: explicit ones, or its ``object_set`` through ``resolver``."""
    if protocol.object_ids is not None:
        return protocol.object_ids
    assert protocol.object_set is not None
    fn = resolve_trial_fn(resolver or DEFAULT_OBJECT_RESOLVER)
    ids = tuple(str(i) for i in fn(protocol.object_set))
    if not ids or len(set(ids)) != len(ids):
        raise ConfigError(
            f"object set {protocol.object_set!r} resolved to {list(ids)}; need distinct ids"
        )
    return ids


def make_task(
    protocol: BenchmarkProtocol,
    planner: str,
    requested_type: str,
    object_id: str,
    pose_index: int,
    trial_index: int,
    planner_kwargs: Mapping[str, Any] | None = None,
    planner_identity: PlannerIdentity | None = None,
) -> dict[str, Any]:
    """The task dict of one trial (JSON-serialisable; the trial function's only input).

    ``planner_identity`` is the runner's; without one (``None`` in the task) the trial function
    records the identity of the planner it builds.
    """
    return _task(
        protocol,
        (protocol.to_dict(), protocol.hash()),
        planner,
        requested_type,
        object_id,
        (pose_index, trial_index),
        planner_kwargs,
        None if planner_identity is None else planner_identity.to_dict(),
    )


def _task(
    protocol: BenchmarkProtocol,
    dict_and_hash: tuple[dict[str, Any], str],
    planner: str,
    requested_type: str,
    object_id: str,
    indices: tuple[int, int],
    planner_kwargs: Mapping[str, Any] | None,
    identity: dict[str, Any] | None,
) -> dict[str, Any]:
    pose_index, trial_index = indices
    return {
        "task_version": TASK_VERSION,
        "protocol": dict_and_hash[0],
        "protocol_hash": dict_and_hash[1],
        "planner": planner,
        "planner_kwargs": dict(planner_kwargs or {}),
        "planner_identity": identity,
        "requested_type": requested_type,
        "object_id": object_id,
        "pose_index": pose_index,
        "trial_index": trial_index,
        "pose_seed": protocol.pose_seed(object_id, pose_index),
        "planner_seed": protocol.planner_seed(object_id, pose_index, trial_index),
    }


def task_key(task: Mapping[str, Any]) -> TrialKey:
    """The unique trial key of a task (same as the record's)."""
    return (
        task["planner"],
        task["requested_type"],
        task["object_id"],
        int(task["pose_index"]),
        int(task["trial_index"]),
    )


def enumerate_tasks(
    protocol: BenchmarkProtocol,
    planners: Sequence[str],
    object_ids: Sequence[str],
    planner_kwargs: Mapping[str, Mapping[str, Any]] | None = None,
    identities: Mapping[str, PlannerIdentity] | None = None,
) -> list[dict[str, Any]]:
    """Every trial of ``planners`` on ``object_ids``: object, pose, planner, type, repeat order.

    ``identities`` (by planner name): see :func:`make_task`.
    """
    if not planners or len(set(planners)) != len(planners):
        raise ConfigError(f"planners must be distinct names, got {list(planners)!r}")
    unknown = sorted(set(planner_kwargs or {}) - set(planners))
    if unknown:
        raise ConfigError(
            f"planner_kwargs for planners not run: {unknown}; running {list(planners)}"
        )
    kwargs = planner_kwargs or {}
    ids = {p: i.to_dict() for p, i in (identities or {}).items()}
    # the protocol's dict and hash once (1-3 ms per task: seconds on paper-large)
    shared = (protocol.to_dict(), protocol.hash())
    return [
        _task(
            protocol,
            shared,
            planner,
            gtype,
            obj,
            (pose, trial),
            kwargs.get(planner),
            ids.get(planner),
        )
        for obj in object_ids
        for pose in range(protocol.poses_per_object)
        for planner in planners
        for gtype in protocol.grasp_types
        for trial in range(protocol.trials_per_cell)
    ]


def group_tasks(
    tasks: Sequence[Mapping[str, Any]], min_chunks: int = 1
) -> list[list[Mapping[str, Any]]]:
    """Chunk tasks by ``(object_id, pose_index)``, in first-seen order.

    When that gives fewer than ``min_chunks`` chunks, the largest are halved (keeping task order)
    until there are enough or every chunk holds one task, so all workers get work.
    """
    groups: dict[tuple[str, int], list[Mapping[str, Any]]] = {}
    for task in tasks:
        groups.setdefault((task["object_id"], int(task["pose_index"])), []).append(task)
    chunks = list(groups.values())
    while 0 < len(chunks) < min_chunks:
        largest = max(range(len(chunks)), key=lambda i: len(chunks[i]))
        chunk = chunks[largest]
        if len(chunk) < 2:
            break
        half = (len(chunk) + 1) // 2
        chunks[largest : largest + 1] = [chunk[:half], chunk[half:]]
    return chunks


def _checked_record(data: Mapping[str, Any], task: Mapping[str, Any]) -> TrialRecord:
    try:
        record = TrialRecord.from_dict(data)
    except RecordSchemaError as exc:
        raise BenchmarkRunError(
            f"the trial function returned a bad record for {task_key(task)}: {exc}"
        ) from None
    expected = {k: task[k] for k in ("protocol_hash", "pose_seed", "planner_seed")}
    if task.get("planner_identity") is not None:
        expected["identity_digest"] = task["planner_identity"]["digest"]
    got = {k: getattr(record, k) for k in expected}
    if record.key != task_key(task) or got != expected:
        raise BenchmarkRunError(
            f"the trial function returned a record for {record.key} {got} "
            f"when running {task_key(task)} {expected}"
        )
    return record


def run_benchmark(
    protocol: BenchmarkProtocol | str,
    planners: Sequence[str],
    out_dir: str | os.PathLike[str],
    backend: str = "local",
    workers: int | None = None,
    trial_fn: TrialFn | str | None = None,
    progress: bool = False,
    *,
    objects: Sequence[str] | None = None,
    planner_kwargs: Mapping[str, Mapping[str, Any]] | None = None,
    address: str | None = None,
    object_resolver: ObjectResolver | str | None = None,
    rerun_changed: bool = False,
    prepare: bool | None = None,
) -> RunSummary:
    """Run (or resume) a benchmark into ``out_dir``.

    Args:
        protocol: A protocol or a registered protocol name.
        planners: Planner names; each runs every (type, object, pose, repeat) of the protocol.
        out_dir: Results directory; created, or resumed when it holds the same protocol.
        backend: ``"local"``, ``"ray"`` or ``"serial"`` (see :mod:`.backends`).
        workers: Worker processes for ``"local"`` (default: the usable CPUs).
        trial_fn: Task dict -> record dict; a picklable callable or ``"module:function"``
            (default :data:`DEFAULT_TRIAL_FN`, imported lazily in the workers).
        progress: Show progress bars (prepare phase; trials with rate and ETA) on stderr. Off
            in library use.
        objects: Run only these of the protocol's objects (others stay gaps in reports).
        planner_kwargs: Keyword arguments per planner name, passed in the task.
        address: Ray cluster address (``backend="ray"``).
        object_resolver: Resolves ``protocol.object_set`` (default :data:`DEFAULT_OBJECT_RESOLVER`).
        rerun_changed: When ``out_dir`` holds a planner's trials under another identity (version,
            package, model, kwargs), move them to ``superseded.jsonl`` and run those rows again,
            instead of refusing.
        prepare: Load (and on first use decompose) the dataset meshes on the workers before
            the trials; None (default): only with the default trial function.

    Raises:
        ProtocolMismatchError: ``out_dir`` holds another protocol's results.
        PlannerChangedError: ``out_dir`` holds a planner's trials under another identity (and
            ``rerun_changed`` is off); the message names what changed.
        UnknownPlannerError, ConfigError: A planner name or its keyword arguments are invalid
            (checked before any work, by building each planner once).
        BenchmarkRunError: The trial function raised or returned a bad record; every trial that
            finished before is stored.
    """
    start = time.perf_counter()
    proto = get_protocol(protocol) if isinstance(protocol, str) else protocol
    fn = trial_fn if trial_fn is not None else DEFAULT_TRIAL_FN
    pool = None
    if backend == "local" and not (Path(out_dir) / RESULTS_FILE).exists():
        # a fresh run: start the workers now, so that their imports overlap the parent's
        # planner builds and task enumeration (seconds of a short run's wall time)
        pool = LocalPool(_check_workers(workers), preload=fn if isinstance(fn, str) else None)
    try:
        return _run(
            proto, planners, out_dir, backend, workers, fn, progress, start, pool,
            objects=objects, planner_kwargs=planner_kwargs, address=address,
            object_resolver=object_resolver, rerun_changed=rerun_changed, prepare=prepare,
        )  # fmt: skip
    finally:
        if pool is not None:
            pool.close()


def _check_workers(workers: int | None) -> int:
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ConfigError(f"workers must be an integer >= 1, got {workers!r}")
    return int(workers or default_workers())


def _run(
    proto: BenchmarkProtocol,
    planners: Sequence[str],
    out_dir: str | os.PathLike[str],
    backend: str,
    workers: int | None,
    fn: TrialFn | str,
    progress: bool,
    start: float,
    pool: LocalPool | None,
    *,
    objects: Sequence[str] | None,
    planner_kwargs: Mapping[str, Mapping[str, Any]] | None,
    address: str | None,
    object_resolver: ObjectResolver | str | None,
    rerun_changed: bool,
    prepare: bool | None,
) -> RunSummary:
    object_ids = resolve_object_ids(proto, object_resolver)
    selected = _select_objects(object_ids, objects)
    kwargs = planner_kwargs or {}
    enumerate_tasks(proto, planners, selected[:1], planner_kwargs)  # names and kwargs keys first
    identity_fn = identity_fn_for(None if fn == DEFAULT_TRIAL_FN else fn)
    identities = {p: identity_fn(p, dict(kwargs.get(p) or {})) for p in planners}
    tasks = enumerate_tasks(proto, planners, selected, planner_kwargs, identities)
    with ResultStore.open(out_dir, proto, object_ids, identities, rerun_changed) as store:
        done = store.done_keys
        todo = [t for t in tasks if task_key(t) not in done]
        n_workers = 1 if backend == "serial" else (workers or default_workers())
        chunks = group_tasks(todo, min_chunks=n_workers)
        phase = None
        if todo and (fn == DEFAULT_TRIAL_FN if prepare is None else prepare):
            from grasp_type_bench.bench.prepare import PREPARE_FN, prepare_tasks

            prep = prepare_tasks(sorted({str(t["object_id"]) for t in todo}, key=selected.index))
            phase = (PREPARE_FN, prep) if prep else None
        run = _Execution(store, progress, min(n_workers, max(1, len(chunks))))
        run.execute(backend, chunks, fn, workers, address, phase, pool)
        summary = RunSummary(
            out_dir=Path(out_dir),
            results_path=store.path,
            protocol_hash=proto.hash(),
            n_tasks=len(tasks),
            n_skipped=len(tasks) - len(todo),
            n_run=run.n_run,
            recovered_torn_bytes=store.recovered_torn_bytes,
            wall_time_s=time.perf_counter() - start,
            identities=identities,
            superseded=dict(store.superseded),
            prepared=run.prepared,
        )
    return summary


def _select_objects(object_ids: Sequence[str], objects: Sequence[str] | None) -> list[str]:
    if objects is None:
        return list(object_ids)
    unknown = [o for o in objects if o not in object_ids]
    if unknown:
        raise ConfigError(f"objects {unknown} are not in the protocol; valid: {list(object_ids)}")
    return [o for o in object_ids if o in set(objects)]


_KEY_FIELDS = ("planner", "requested_type", "object_id", "pose_index", "trial_index")


class _Execution:
    """Consumes a backend's events: stores records, shows progress, stops on the first error."""

    def __init__(self, store: ResultStore, progress: bool, n_workers: int) -> None:
        self.store = store
        self.progress = progress
        self.n_workers = n_workers
        self.n_run = 0
        self.prepared: dict[str, str] = {}

    def execute(
        self,
        backend: str,
        chunks: list[list[Mapping[str, Any]]],
        trial_fn: TrialFn | str,
        workers: int | None,
        address: str | None,
        prepare: Any,
        pool: LocalPool | None,
    ) -> None:
        by_key = {task_key(t): t for chunk in chunks for t in chunk}
        total = len(by_key)
        events = iter_chunk_results(
            backend, chunks, trial_fn, workers=workers, address=address, prepare=prepare, pool=pool
        )
        n_prep = len(prepare[1]) if prepare else 0
        prep_bar = RunProgress(
            n_prep,
            f"preparing {n_prep} meshes (convex decomposition on first use, ~20 s each, cached)",
            "mesh",
            warmup=self.n_workers,
            enabled=self.progress and n_prep > 0,
        )
        bar: RunProgress | None = None
        try:
            for event in events:
                if event["phase"] == "prepare":
                    for data in event["records"]:
                        self.prepared[str(data["object_id"])] = str(data.get("cache", ""))
                        prep_bar.update(1)
                else:
                    if bar is None:
                        prep_bar.close()
                        bar = RunProgress(total, "trials", "trial", self.n_workers, self.progress)
                    for data in event["records"]:
                        self._store(data, by_key)
                        bar.update(1)
                if event["error"] is not None:
                    self._raise(event)
        finally:
            close = getattr(events, "close", None)
            if close is not None:
                close()
            prep_bar.close()
            if bar is not None:
                bar.close()

    def _store(self, data: Mapping[str, Any], by_key: Mapping[Any, Mapping[str, Any]]) -> None:
        key = tuple(data.get(f) for f in _KEY_FIELDS)
        task = by_key.get(key)
        if task is None:
            raise BenchmarkRunError(
                f"the trial function returned a record for an unknown trial {key}"
            )
        self.store.append(_checked_record(data, task))
        self.n_run += 1

    def _raise(self, event: Mapping[str, Any]) -> None:
        err = event["error"]
        if event["phase"] == "prepare":
            raise BenchmarkRunError(
                f"preparing the objects failed (no trial has run):\n{err['traceback']}"
            )
        raise BenchmarkRunError(
            f"trial {err['task']} raised; {self.n_run} finished trials are stored in "
            f"{self.store.path} and a rerun resumes after them.\n{err['traceback']}"
        )
