"""What runs inside a benchmark worker process.

Workers run with one thread per math library (spare threads steal the other core:
docs/performance.md, "Early measurements").
OpenBLAS and OpenMP read these variables when they load, and ``import grasp_type_bench`` already
loads numpy, so the backends put :data:`THREAD_ENV` into the environment the worker processes
start with; :func:`init_worker` repeats it for libraries loaded later.

Workers die with their parent: :func:`die_with_parent` asks Linux to send SIGKILL when the parent
goes (``prctl(PR_SET_PDEATHSIG)``) and, on every platform, starts a watchdog thread that exits
the process once its parent is gone (``os.getppid()`` changes), so a ``kill -9`` of the bench
leaves no worker behind; the multiprocessing resource tracker, which exits when the last process
holding its pipe does, goes with them.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from typing import Any

__all__ = [
    "THREAD_ENV",
    "TrialFn",
    "die_with_parent",
    "init_worker",
    "resolve_trial_fn",
    "run_chunk",
    "worker_main",
]

#: Environment of every worker: one thread per math library.
THREAD_ENV: dict[str, str] = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "LP_NUM_THREADS": "1",
}

#: A trial function: task dict in, TrialRecord dict out.
TrialFn = Callable[[Mapping[str, Any]], Mapping[str, Any]]

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
#: How often the watchdog looks for its parent [s].
WATCHDOG_PERIOD_S = 0.5


def die_with_parent(parent_pid: int | None = None) -> None:
    """End this process when its parent process ends (even by SIGKILL).

    Args:
        parent_pid: The parent's pid as the parent saw it; None: ``os.getppid()`` now. If the
            parent is already gone (re-parented before this call), the process exits at once.
    """
    expected = os.getppid() if parent_pid is None else parent_pid
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - unusual libc
            pass
    if os.getppid() != expected:  # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(WATCHDOG_PERIOD_S)
            if os.getppid() != expected:
                os._exit(1)

    threading.Thread(target=watch, name="grasp-type-bench-parent-watchdog", daemon=True).start()


def init_worker(parent_pid: int | None = None) -> None:
    """Worker start-up: one thread per math library; die with the parent process."""
    os.environ.update(THREAD_ENV)
    die_with_parent(parent_pid)


def resolve_trial_fn(spec: str | Callable[..., Any]) -> Callable[..., Any]:
    """A callable, or ``"package.module:function"`` imported now."""
    if callable(spec):
        return spec
    from grasp_type_bench.errors import ConfigError

    module_name, sep, attr = str(spec).partition(":")
    if not sep or not module_name or not attr:
        raise ConfigError(f"trial function must be 'package.module:function', got {spec!r}")
    try:
        fn = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f"cannot import {spec!r}: {exc}") from exc
    if not callable(fn):
        raise ConfigError(f"{spec!r} is not callable")
    return fn


def _task_key(task: Mapping[str, Any]) -> dict[str, Any]:
    fields = ("planner", "requested_type", "object_id", "pose_index", "trial_index")
    return {k: task.get(k) for k in fields}


def run_chunk(trial_fn: str | TrialFn, tasks: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Run tasks in order; stop at the first exception and return what finished.

    Returns:
        ``{"records": [record dicts], "error": None}``, or with ``"error"`` set to
        ``{"task": the failing task's key fields, "traceback": text}``.
    """
    os.environ.update(THREAD_ENV)
    fn = resolve_trial_fn(trial_fn)
    records: list[dict[str, Any]] = []
    for task in tasks:
        try:
            records.append(dict(fn(task)))
        except Exception:
            return {
                "records": records,
                "error": {"task": _task_key(task), "traceback": traceback.format_exc()},
            }
    return {"records": records, "error": None}


def worker_main(conn: Any, parent_pid: int, preload: str | None = None) -> None:
    """A local-backend worker: run the chunks the parent sends over ``conn``, one at a time.

    ``preload`` (``"module:function"``) is imported first, and its module's ``warm_up()``
    called if it has one; a failure there is left for the first chunk to report.

    Protocol (pickled tuples over a duplex pipe): the worker sends ``("ready",)``; the parent
    answers ``(fn_spec, tasks)`` or ``None`` (stop). For each task the worker sends
    ``("record", dict)``, or ``("error", {"task", "traceback"})`` and drops the rest of the
    chunk; after the chunk ``("ready",)`` again. One record per message, so the parent stores
    every finished trial at once.
    """
    init_worker(parent_pid)
    fns: dict[Any, Callable[..., Any]] = {}
    if preload is not None:
        try:
            fns[preload] = resolve_trial_fn(preload)
            warm_up = getattr(importlib.import_module(preload.partition(":")[0]), "warm_up", None)
            if callable(warm_up):
                warm_up()
        except Exception:  # reported with its traceback when the first chunk resolves it
            fns.pop(preload, None)
    try:
        conn.send(("ready",))
        while True:
            message = conn.recv()
            if message is None:
                break
            spec, tasks = message
            try:
                fn = fns.get(spec) if isinstance(spec, str) else spec
                if fn is None:
                    fn = fns[spec] = resolve_trial_fn(spec)
            except Exception:
                conn.send(("error", {"task": {}, "traceback": traceback.format_exc()}))
                conn.send(("ready",))
                continue
            for task in tasks:
                try:
                    record = dict(fn(task))
                except Exception:
                    conn.send(
                        ("error", {"task": _task_key(task), "traceback": traceback.format_exc()})
                    )
                    break
                conn.send(("record", record))
            conn.send(("ready",))
    except (EOFError, BrokenPipeError, KeyboardInterrupt):  # the parent went away or stopped us
        pass
    finally:
        conn.close()
