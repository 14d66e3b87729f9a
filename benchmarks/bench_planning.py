"""Planning time per request, as the benchmark measures it, on one core: median, p95, max.

Target (the learned-planner issue): p95 of at most 50 ms per plan on the 2-vCPU development
machine. The benchmark's records carry the same ``planning_time_s``, but there the workers
share the cores with each other and with the parent; this script renders each (object, pose)
of a protocol once, then plans every requested type of every pose in the benchmark's order
(precision, then power: the first request of a pose carries its perception, which the learned
planners remember for the second), one planner at a time, in one process. ``--breakdown`` also
times the learned planners' stages (perception, the heuristic's starts, the sampled starts,
MAP with the checks of its results) by wrapping their methods.

Usage::

    MUJOCO_GL=egl GRASP_TYPE_BENCH_YCB=/path/to/ycb .venv/bin/python benchmarks/bench_planning.py \
        [--protocol paper] [--planners type-aware,type-free,heuristic] [--objects IDS] \
        [--planner-kwargs JSON] [--repeats 1] [--breakdown] [--json PATH]

Run it against an older checkout (``PYTHONPATH=OLD``) in the same window for a before/after
comparison: the machine's speed drifts by 10-20 % over an hour.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "LP_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, before numpy is imported
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

#: The learned planners' stages timed by ``--breakdown`` (method names of ``_LearnedPlanner``).
STAGES = ("_perceive", "_heuristic_starts", "_rank_and_check", "_optimise")


def _observations(protocol: Any, object_ids: list[str]) -> list[tuple[str, int, dict]]:
    """Each (object, pose) of the protocol rendered once, as the benchmark renders it."""
    from grasp_type_bench.bench import protocol_observations

    return list(protocol_observations(protocol, object_ids))


def _timed(stages: dict[str, float]) -> Callable[[], None]:
    """Wrap the learned planners' stage methods to add their wall time to ``stages``; returns
    the function that unwraps them."""
    from grasp_type_bench.learning import planner as LP

    originals = {name: getattr(LP._LearnedPlanner, name) for name in STAGES}

    def wrap(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def inner(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                stages[name] += time.perf_counter() - start

        return inner

    for name, fn in originals.items():
        setattr(LP._LearnedPlanner, name, wrap(name, fn))

    def undo() -> None:
        for name, fn in originals.items():
            setattr(LP._LearnedPlanner, name, fn)

    return undo


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--protocol", default="paper")
    p.add_argument("--planners", default="type-aware,type-free,heuristic")
    p.add_argument("--objects", default=None, help="comma-separated subset of object ids")
    p.add_argument("--planner-kwargs", default="{}", help="JSON object per planner name")
    p.add_argument("--repeats", type=int, default=1, help="passes over the poses (fresh planner)")
    p.add_argument("--breakdown", action="store_true", help="time the learned planners' stages")
    p.add_argument("--json", default=None, help="write the results here")
    args = p.parse_args()

    from grasp_type_bench.bench import env_execution_protocol
    from grasp_type_bench.bench.protocol import get_protocol
    from grasp_type_bench.bench.runner import resolve_object_ids
    from grasp_type_bench.errors import GraspTypeBenchError
    from grasp_type_bench.grasp_types import parse_grasp_type
    from grasp_type_bench.planners import make_planner

    protocol = get_protocol(args.protocol)
    ids = args.objects.split(",") if args.objects else list(resolve_object_ids(protocol))
    kwargs_by_name = json.loads(args.planner_kwargs)
    names = args.planners.split(",")
    t0 = time.perf_counter()
    poses = _observations(protocol, ids)
    print(
        f"{args.protocol}: {len(poses)} poses of {len(ids)} objects rendered in "
        f"{time.perf_counter() - t0:.1f} s; {platform.processor() or platform.machine()}, "
        f"load {os.getloadavg()[0]:.2f}"
    )
    execution = env_execution_protocol(protocol)
    results: dict[str, Any] = {}
    for name in names:
        times: dict[str, list[float]] = defaultdict(list)
        stages: dict[str, float] = defaultdict(float)
        undo = _timed(stages) if args.breakdown else None
        try:
            for _ in range(args.repeats):
                planner = make_planner(name, **kwargs_by_name.get(name, {}))
                if getattr(planner, "privileged", False):
                    raise SystemExit(f"{name}: a privileged planner needs the trial's ground truth")
                if hasattr(planner, "bind_env"):
                    planner.bind_env(execution)
                for _, _, obs in poses:
                    for label in protocol.grasp_types:
                        gtype = parse_grasp_type(label)
                        start = time.perf_counter()
                        with contextlib.suppress(GraspTypeBenchError):  # refusals are timed
                            planner.plan(obs, gtype)
                        times[gtype.label].append(time.perf_counter() - start)
        finally:
            if undo is not None:
                undo()
        row: dict[str, Any] = {}
        for label, values in times.items():
            ms = 1000 * np.asarray(values)
            row[label] = {
                "n": len(ms),
                "median_ms": round(float(np.median(ms)), 2),
                "p95_ms": round(float(np.percentile(ms, 95)), 2),
                "max_ms": round(float(ms.max()), 2),
            }
            print(
                f"{name:12s} {label:9s} n {len(ms):4d}  median {row[label]['median_ms']:6.1f}  "
                f"p95 {row[label]['p95_ms']:6.1f}  max {row[label]['max_ms']:6.1f} ms"
            )
        if stages:
            n_requests = sum(len(v) for v in times.values())
            row["stages_ms_per_request"] = {
                k: round(1000 * v / n_requests, 2) for k, v in stages.items()
            }
            print(
                f"{name:12s} stages per request: "
                + ", ".join(f"{k} {v:.1f} ms" for k, v in row["stages_ms_per_request"].items())
            )
        results[name] = row
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"protocol": args.protocol, "planners": results}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
