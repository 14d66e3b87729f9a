"""Execution backends: run chunks of trial tasks and yield their results as they arrive.

* ``"serial"``: in this process, one chunk after another (debugging, profiling).
* ``"local"``: a :class:`concurrent.futures.ProcessPoolExecutor` on the ``spawn`` context, each
  worker with one thread per math library (:data:`THREAD_ENV`).
* ``"ray"``: Ray tasks (``num_cpus=1`` each) on the cluster at ``address`` or a local one; an
  already initialised Ray session is used as is.

Every backend calls the same :func:`run_chunk`, so the records do not depend on the backend.
The caller (the runner) writes results; backends never touch the store.
"""

from __future__ import annotations

import contextlib
import difflib
import multiprocessing
import os
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from grasp_type_bench.bench._worker import THREAD_ENV, TrialFn, init_worker, run_chunk
from grasp_type_bench.bench.errors import BenchmarkRunError
from grasp_type_bench.errors import ConfigError

__all__ = ["BACKENDS", "THREAD_ENV", "default_workers", "iter_chunk_results"]

#: Names accepted by ``run_benchmark(backend=...)`` and ``--backend``.
BACKENDS: tuple[str, ...] = ("local", "ray", "serial")

Chunk = Sequence[Mapping[str, Any]]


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
) -> Iterator[dict[str, Any]]:
    """Run every chunk on ``backend``; yield each chunk's result dict as it completes.

    Closing the iterator early (the runner does on an error) cancels chunks not yet started.

    Args:
        backend: One of :data:`BACKENDS`.
        chunks: Lists of task dicts; a chunk runs in order in one worker.
        trial_fn: A picklable callable or ``"module:function"``.
        workers: Worker processes for ``"local"`` (default: :func:`default_workers`).
        address: Ray cluster address for ``"ray"`` (default: start a local one).
    """
    if backend not in BACKENDS:
        close = difflib.get_close_matches(str(backend), BACKENDS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}{hint}")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ConfigError(f"workers must be an integer >= 1, got {workers!r}")
    if backend == "serial":
        return (run_chunk(trial_fn, chunk) for chunk in chunks)
    if backend == "local":
        return _iter_local(chunks, trial_fn, workers or default_workers())
    return _iter_ray(chunks, trial_fn, address)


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


def _iter_local(
    chunks: Sequence[Chunk], trial_fn: str | TrialFn, workers: int
) -> Iterator[dict[str, Any]]:
    if not chunks:
        return
    context = multiprocessing.get_context("spawn")
    with _thread_env():
        pool = ProcessPoolExecutor(
            max_workers=min(workers, len(chunks)), mp_context=context, initializer=init_worker
        )
        pending: set[Future[dict[str, Any]]] = {
            pool.submit(run_chunk, trial_fn, list(chunk)) for chunk in chunks
        }
    try:
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            broken: BaseException | None = None
            for future in done:  # every finished chunk is handed over before a failure
                exc = future.exception()
                if exc is None:
                    yield future.result()
                elif isinstance(exc, BrokenProcessPool):
                    broken = exc
                else:
                    raise exc
            if broken is not None:
                raise BenchmarkRunError(
                    "a benchmark worker process died (killed, out of memory or a crash in "
                    f"native code: {broken}); finished trials are stored and a rerun resumes"
                ) from broken
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _iter_ray(
    chunks: Sequence[Chunk], trial_fn: str | TrialFn, address: str | None
) -> Iterator[dict[str, Any]]:
    if not chunks:  # nothing to do: do not start a cluster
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
    pending = [remote.remote(trial_fn, list(chunk)) for chunk in chunks]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    result = ray.get(ref)
                except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError) as exc:
                    raise BenchmarkRunError(
                        f"a Ray worker died ({exc}); finished trials are stored and a rerun resumes"
                    ) from exc
                yield result
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()
