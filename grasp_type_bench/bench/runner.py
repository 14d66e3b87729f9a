"""The benchmark runner: enumerate trials, skip the done ones, run the rest, store each result.

A *task* is the JSON-serialisable dict a trial function receives (:func:`make_task`). Tasks of
the same ``(object_id, pose_index)`` are grouped into one chunk that runs in one worker, so the
trial function can render that pose's observation once and reuse it for every planner and type
(a per-worker cache in the trial function). Results are written by this process, one fsync'd line
per trial, as chunks finish; an interrupted run resumes by skipping the keys already stored.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from grasp_type_bench.bench._worker import TrialFn, resolve_trial_fn
from grasp_type_bench.bench.backends import default_workers, iter_chunk_results
from grasp_type_bench.bench.errors import BenchmarkRunError, RecordSchemaError
from grasp_type_bench.bench.protocol import BenchmarkProtocol, get_protocol
from grasp_type_bench.bench.records import TrialKey, TrialRecord
from grasp_type_bench.bench.store import ResultStore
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
#: Resolves a protocol's ``object_set`` name to object ids.
DEFAULT_OBJECT_RESOLVER = "grasp_type_bench.objects:object_set"
#: Version of the task dict layout.
TASK_VERSION = 1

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
    """

    out_dir: Path
    results_path: Path
    protocol_hash: str
    n_tasks: int
    n_skipped: int
    n_run: int
    recovered_torn_bytes: int
    wall_time_s: float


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
) -> dict[str, Any]:
    """The task dict of one trial (JSON-serialisable; the trial function's only input)."""
    return {
        "task_version": TASK_VERSION,
        "protocol": protocol.to_dict(),
        "protocol_hash": protocol.hash(),
        "planner": planner,
        "planner_kwargs": dict(planner_kwargs or {}),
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
) -> list[dict[str, Any]]:
    """Every trial of ``planners`` on ``object_ids``: object, pose, planner, type, repeat order."""
    if not planners or len(set(planners)) != len(planners):
        raise ConfigError(f"planners must be distinct names, got {list(planners)!r}")
    unknown = sorted(set(planner_kwargs or {}) - set(planners))
    if unknown:
        raise ConfigError(
            f"planner_kwargs for planners not run: {unknown}; running {list(planners)}"
        )
    kwargs = planner_kwargs or {}
    return [
        make_task(protocol, planner, gtype, obj, pose, trial, kwargs.get(planner))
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
        progress: Show a tqdm bar (trials/s, ETA) on stderr. Off in library use.
        objects: Run only these of the protocol's objects (others stay gaps in reports).
        planner_kwargs: Keyword arguments per planner name, passed in the task.
        address: Ray cluster address (``backend="ray"``).
        object_resolver: Resolves ``protocol.object_set`` (default :data:`DEFAULT_OBJECT_RESOLVER`).

    Raises:
        ProtocolMismatchError: ``out_dir`` holds another protocol's results.
        BenchmarkRunError: The trial function raised or returned a bad record; every trial that
            finished before is stored.
    """
    start = time.perf_counter()
    proto = get_protocol(protocol) if isinstance(protocol, str) else protocol
    object_ids = resolve_object_ids(proto, object_resolver)
    selected = _select_objects(object_ids, objects)
    tasks = enumerate_tasks(proto, planners, selected, planner_kwargs)
    with ResultStore.open(out_dir, proto, object_ids) as store:
        done = store.done_keys
        todo = [t for t in tasks if task_key(t) not in done]
        n_workers = 1 if backend == "serial" else (workers or default_workers())
        chunks = group_tasks(todo, min_chunks=n_workers)
        fn = trial_fn if trial_fn is not None else DEFAULT_TRIAL_FN
        n_run = _execute(store, chunks, fn, backend, workers, address, progress, len(todo))
        summary = RunSummary(
            out_dir=Path(out_dir),
            results_path=store.path,
            protocol_hash=proto.hash(),
            n_tasks=len(tasks),
            n_skipped=len(tasks) - len(todo),
            n_run=n_run,
            recovered_torn_bytes=store.recovered_torn_bytes,
            wall_time_s=time.perf_counter() - start,
        )
    return summary


def _select_objects(object_ids: Sequence[str], objects: Sequence[str] | None) -> list[str]:
    if objects is None:
        return list(object_ids)
    unknown = [o for o in objects if o not in object_ids]
    if unknown:
        raise ConfigError(f"objects {unknown} are not in the protocol; valid: {list(object_ids)}")
    return [o for o in object_ids if o in set(objects)]


def _execute(
    store: ResultStore,
    chunks: list[list[Mapping[str, Any]]],
    trial_fn: TrialFn | str,
    backend: str,
    workers: int | None,
    address: str | None,
    progress: bool,
    total: int,
) -> int:
    from tqdm import tqdm

    by_key = {task_key(t): t for chunk in chunks for t in chunk}
    n_run = 0
    results = iter_chunk_results(backend, chunks, trial_fn, workers=workers, address=address)
    with tqdm(total=total, unit="trial", disable=not progress, dynamic_ncols=True) as bar:
        try:
            for result in results:
                for data in result["records"]:
                    fields = ("planner", "requested_type", "object_id", "pose_index", "trial_index")
                    key = tuple(data.get(f) for f in fields)
                    task = by_key.get(key)
                    if task is None:
                        raise BenchmarkRunError(
                            f"the trial function returned a record for an unknown trial {key}"
                        )
                    store.append(_checked_record(data, task))
                    n_run += 1
                    bar.update(1)
                if result["error"] is not None:
                    err = result["error"]
                    raise BenchmarkRunError(
                        f"trial {err['task']} raised; {n_run} finished trials are stored in "
                        f"{store.path} and a rerun resumes after them.\n{err['traceback']}"
                    )
        finally:
            close = getattr(results, "close", None)
            if close is not None:
                close()
    return n_run
