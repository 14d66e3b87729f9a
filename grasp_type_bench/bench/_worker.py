"""What runs inside a benchmark worker process.

Workers run with one thread per math library (spare threads steal the other core:
docs/performance.md, "Early measurements").
OpenBLAS and OpenMP read these variables when they load, and ``import grasp_type_bench`` already
loads numpy, so the backends put :data:`THREAD_ENV` into the environment the worker processes
start with; :func:`init_worker` repeats it for libraries loaded later.
"""

from __future__ import annotations

import importlib
import os
import traceback
from collections.abc import Callable, Mapping, Sequence
from typing import Any

__all__ = ["THREAD_ENV", "TrialFn", "init_worker", "resolve_trial_fn", "run_chunk"]

#: Environment of every worker: one thread per math library.
THREAD_ENV: dict[str, str] = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "LP_NUM_THREADS": "1",
}

#: A trial function: task dict in, TrialRecord dict out.
TrialFn = Callable[[Mapping[str, Any]], Mapping[str, Any]]


def init_worker() -> None:
    """Process-pool initializer: one thread per math library."""
    os.environ.update(THREAD_ENV)


def resolve_trial_fn(spec: str | Callable[..., Any]) -> Callable[..., Any]:
    """A callable, or ``"package.module:function"`` imported now."""
    if callable(spec):
        return spec
    module_name, sep, attr = str(spec).partition(":")
    if not sep or not module_name or not attr:
        from grasp_type_bench.errors import ConfigError

        raise ConfigError(f"trial function must be 'package.module:function', got {spec!r}")
    try:
        fn = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as exc:
        from grasp_type_bench.errors import ConfigError

        raise ConfigError(f"cannot import {spec!r}: {exc}") from exc
    if not callable(fn):
        from grasp_type_bench.errors import ConfigError

        raise ConfigError(f"{spec!r} is not callable")
    return fn


def run_chunk(trial_fn: str | TrialFn, tasks: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Run tasks in order; stop at the first exception and return what finished.

    Returns:
        ``{"records": [record dicts], "error": None}``, or with ``"error"`` set to
        ``{"task": the failing task's key fields, "traceback": text}``.
    """
    init_worker()
    fn = resolve_trial_fn(trial_fn)
    records: list[dict[str, Any]] = []
    for task in tasks:
        try:
            records.append(dict(fn(task)))
        except Exception:
            key = {k: task.get(k) for k in ("planner", "requested_type", "object_id", "pose_index")}
            key["trial_index"] = task.get("trial_index")
            return {"records": records, "error": {"task": key, "traceback": traceback.format_exc()}}
    return {"records": records, "error": None}
