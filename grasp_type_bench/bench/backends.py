"""Execution backends: run chunks of trial tasks and yield their results as they arrive.

* ``"serial"``: in this process, one chunk after another (debugging, profiling).
* ``"local"``: worker processes on the ``spawn`` context, each with one thread per math library
  (:data:`THREAD_ENV`), dying with their parent (:func:`~._worker.die_with_parent`). The parent
  hands out chunks one at a time with object affinity (:class:`~.scheduler.AffinityScheduler`:
  each worker builds only the scenes of the objects it runs) and receives every record as soon
  as its trial ends, over one pipe per worker.
* ``"ray"``: Ray tasks (``num_cpus=1`` each) on the cluster at ``address`` or a local one; an
  already initialised Ray session is used as is.

Every backend runs the same trial function on the same tasks, so the records do not depend on the
backend. An optional *prepare* phase (one task per object: load it, decomposing its mesh on first
use) runs on the same workers before any trial. The caller (the runner) writes results; backends
never touch the store.

Each yielded event is ``{"phase": "prepare" | "trial", "records": [dicts], "error": None or
{"task", "traceback"}, "worker": id}``.
"""

from __future__ import annotations

import contextlib
import difflib
import multiprocessing
import os
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from multiprocessing.connection import wait
from typing import Any

from grasp_type_bench.bench._worker import THREAD_ENV, TrialFn, run_chunk, worker_main
from grasp_type_bench.bench.errors import BenchmarkRunError
from grasp_type_bench.bench.scheduler import AffinityScheduler
from grasp_type_bench.errors import ConfigError

__all__ = [
    "BACKENDS",
    "THREAD_ENV",
    "LocalPool",
    "Prepare",
    "default_workers",
    "iter_chunk_results",
]

#: Names accepted by ``run_benchmark(backend=...)`` and ``--backend``.
BACKENDS: tuple[str, ...] = ("local", "ray", "serial")

Chunk = Sequence[Mapping[str, Any]]
#: A prepare phase: the function ``"module:function"`` and its tasks (one per object).
Prepare = tuple[str, Sequence[Mapping[str, Any]]]
#: How long the parent waits for a message before it checks that every worker lives [s].
_POLL_S = 1.0
_DIED = (
    "a benchmark worker process died (killed, out of memory or a crash in native code{detail}); "
    "finished trials are stored and a rerun resumes"
)


def default_workers() -> int:
    """CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return max(1, os.cpu_count() or 1)


def iter_chunk_results(
    backend: str,
    chunks: Sequence[Chunk],
    trial_fn: str | TrialFn,
    workers: int | None = None,
    address: str | None = None,
    prepare: Prepare | None = None,
    pool: LocalPool | None = None,
) -> Iterator[dict[str, Any]]:
    """Run every chunk on ``backend``; yield events (module docstring) as results arrive.

    Closing the iterator early (the runner does on an error) stops the workers.

    Args:
        backend: One of :data:`BACKENDS`.
        chunks: Lists of task dicts; a chunk runs in order in one worker.
        trial_fn: A picklable callable or ``"module:function"``.
        workers: Worker processes for ``"local"`` (default: :func:`default_workers`).
        address: Ray cluster address for ``"ray"`` (default: start a local one).
        prepare: Tasks to run, each alone, before any chunk (see the module docstring).
        pool: For ``"local"``: workers started earlier (:class:`LocalPool`, e.g. while the
            caller was still preparing the tasks); this call closes it. None: start them here.
    """
    if backend not in BACKENDS:
        close = difflib.get_close_matches(str(backend), BACKENDS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}{hint}")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ConfigError(f"workers must be an integer >= 1, got {workers!r}")
    if backend == "serial":
        return _iter_serial(chunks, trial_fn, prepare)
    if backend == "local":
        return _iter_local(chunks, trial_fn, workers or default_workers(), prepare, pool)
    return _iter_ray(chunks, trial_fn, address, prepare)


def _event(phase: str, result: Mapping[str, Any], worker: Any = 0) -> dict[str, Any]:
    return {
        "phase": phase,
        "records": result["records"],
        "error": result["error"],
        "worker": worker,
    }


def _iter_serial(
    chunks: Sequence[Chunk], trial_fn: str | TrialFn, prepare: Prepare | None
) -> Iterator[dict[str, Any]]:
    if prepare is not None:
        for task in prepare[1]:
            yield _event("prepare", run_chunk(prepare[0], [task]))
    for chunk in chunks:
        yield _event("trial", run_chunk(trial_fn, chunk))


@contextlib.contextmanager
def _thread_env() -> Iterator[None]:
    """Set :data:`THREAD_ENV` while workers spawn, so they inherit it before any import."""
    saved = {k: os.environ.get(k) for k in THREAD_ENV}
    os.environ.update(THREAD_ENV)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


class LocalPool:
    """Worker processes, one duplex pipe each; the parent decides what each runs next.

    Args:
        n_workers: Processes to start (now).
        preload: A trial function ``"module:function"`` each worker imports at once (and whose
            module's ``warm_up()`` it calls, if there is one), so that the imports run while the
            parent is still busy, not after the first task arrives.
    """

    def __init__(self, n_workers: int, preload: str | None = None) -> None:
        context = multiprocessing.get_context("spawn")
        self.procs: dict[int, Any] = {}
        self.conns: dict[int, Any] = {}
        with _thread_env():
            for wid in range(n_workers):
                parent_end, child_end = context.Pipe(duplex=True)
                proc = context.Process(
                    target=worker_main,
                    args=(child_end, os.getpid(), preload),
                    name=f"grasp-type-bench-worker-{wid}",
                    daemon=True,
                )
                proc.start()
                child_end.close()  # the parent sees EOF when the worker dies
                self.procs[wid], self.conns[wid] = proc, parent_end

    def receive(self) -> list[tuple[int, tuple[Any, ...]]]:
        """Messages of the workers that sent one; raises if a worker died."""
        if not self.conns:
            return []
        by_conn = {conn: wid for wid, conn in self.conns.items()}
        ready = wait(list(by_conn), timeout=_POLL_S)
        if not ready:
            for wid in self.conns:
                code = self.procs[wid].exitcode
                if code is not None:
                    raise BenchmarkRunError(_DIED.format(detail=f": exit code {code}"))
            return []
        out: list[tuple[int, tuple[Any, ...]]] = []
        for ready_conn in ready:
            wid = by_conn[ready_conn]
            try:
                out.append((wid, self.conns[wid].recv()))
            except (EOFError, OSError):
                self.procs[wid].join(timeout=5)
                code = self.procs[wid].exitcode
                raise BenchmarkRunError(_DIED.format(detail=f": exit code {code}")) from None
        return out

    def send(self, wid: int, message: Any) -> None:
        self.conns[wid].send(message)
        if message is None:  # stopped: no more messages expected from it
            self.conns.pop(wid).close()

    def close(self) -> None:
        for wid in list(self.conns):
            with contextlib.suppress(OSError, ValueError):
                self.send(wid, None)
        for proc in self.procs.values():
            proc.join(timeout=5)
            if proc.exitcode is None:
                proc.kill()
                proc.join(timeout=5)


def _iter_local(
    chunks: Sequence[Chunk],
    trial_fn: str | TrialFn,
    workers: int,
    prepare: Prepare | None,
    started: LocalPool | None = None,
) -> Iterator[dict[str, Any]]:
    prep_fn, prep_tasks = prepare if prepare is not None else ("", ())
    n_workers = min(workers, max(len(chunks), len(prep_tasks)))
    if n_workers < 1:
        if started is not None:
            started.close()
        return
    pool = started if started is not None else LocalPool(n_workers)
    prep_queue = deque([task] for task in prep_tasks)
    prep_running: set[int] = set()
    waiting: list[int] = []  # workers done with preparing while others still prepare
    scheduler = AffinityScheduler(chunks)
    phase: dict[int, str] = {}

    def assign(wid: int) -> None:
        prep_running.discard(wid)
        if prep_queue:
            prep_running.add(wid)
            phase[wid] = "prepare"
            pool.send(wid, (prep_fn, prep_queue.popleft()))
            return
        if prep_running:  # trials start once every object is prepared
            waiting.append(wid)
            return
        for w in [*waiting, wid]:
            chunk = scheduler.next_chunk(w)
            phase[w] = "trial"
            pool.send(w, None if chunk is None else (trial_fn, list(chunk)))
        waiting.clear()

    try:
        while pool.conns:
            for wid, message in pool.receive():
                if message[0] == "ready":
                    assign(wid)
                elif message[0] == "record":
                    yield {
                        "phase": phase[wid],
                        "records": [message[1]],
                        "error": None,
                        "worker": wid,
                    }
                else:
                    yield {"phase": phase[wid], "records": [], "error": message[1], "worker": wid}
    finally:
        pool.close()


def _iter_ray(
    chunks: Sequence[Chunk], trial_fn: str | TrialFn, address: str | None, prepare: Prepare | None
) -> Iterator[dict[str, Any]]:
    if not chunks and prepare is None:  # nothing to do: do not start a cluster
        return
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "the ray backend needs Ray: pip install 'grasp-type-bench[ray]'"
        ) from None
    started = False
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
        started = True
    remote = ray.remote(num_cpus=1)(run_chunk).options(runtime_env={"env_vars": dict(THREAD_ENV)})
    pending: list[Any] = []
    try:
        phases = [("trial", trial_fn, [list(c) for c in chunks])]
        if prepare is not None:
            phases.insert(0, ("prepare", prepare[0], [[t] for t in prepare[1]]))
        for phase, fn, batches in phases:
            pending = [remote.remote(fn, batch) for batch in batches]
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    try:
                        result = ray.get(ref)
                    except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError) as exc:
                        raise BenchmarkRunError(
                            f"a Ray worker died ({exc}); finished trials are stored and a rerun "
                            "resumes"
                        ) from exc
                    yield _event(phase, result)
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()
