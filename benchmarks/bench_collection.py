"""Data-collection throughput: trials/s on 1 and 2 worker processes and the parallel efficiency.

Runs the real collector (GraspType-v0 with the arm, the noisy heuristic, ``spawn_region="train"``,
the collection defaults of ``grasp-type-bench collect``) into temporary directories, once per
worker count, on the same trials (same seed, so the same objects, poses and grasps).

Two rates per run: ``wall`` = trials / whole call (process start-up, imports and scene
compilation included) and ``steady`` = trials between the first and the last finished trial /
the time between them (what a long collection sees). Parallel efficiency = rate(W) / (W x rate(1)).

Usage::

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_collection.py [--trials 40] [--workers 1,2]
        [--objects builtin-train] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS"):
    os.environ[_var] = "1"
os.environ.setdefault("MUJOCO_GL", "egl")


def _run(objects: tuple[str, ...], trials: int, workers: int, seed: int) -> dict[str, float]:
    from grasp_type_bench.learning.collection import (
        COLLECTION_HEURISTIC,
        CollectionConfig,
        collect,
    )

    config = CollectionConfig(
        object_ids=objects,
        trials=trials,
        seed=seed,
        workers=workers,
        shard_size=10_000,
        heuristic=COLLECTION_HEURISTIC,
    )
    stamps: list[float] = []
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        summary = collect(config, out, progress=lambda _p, _n: stamps.append(time.perf_counter()))
        end = time.perf_counter()
    n = summary.new_trials
    steady = (n - 1) / (stamps[-1] - stamps[0]) if n > 1 and stamps[-1] > stamps[0] else 0.0
    return {"trials": n, "wall_s": end - start, "wall": n / (end - start), "steady": steady}


def main() -> None:
    """Parse arguments, run once per worker count, print rates and efficiencies."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=40, help="trials per grasp type [40]")
    parser.add_argument("--workers", default="1,2", help="comma-separated worker counts [1,2]")
    parser.add_argument("--objects", default="builtin-train", help="object set [builtin-train]")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    from grasp_type_bench.objects import object_set

    objects = tuple(object_set(args.objects))
    counts = [int(w) for w in args.workers.split(",")]
    print(
        f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
        f"load average {os.getloadavg()[0]:.1f}; {args.objects} ({len(objects)} objects), "
        f"{args.trials} trials per type x 2 types"
    )
    results = {w: _run(objects, args.trials, w, args.seed) for w in counts}
    base = results[counts[0]]
    print(f"{'workers':>7} {'trials':>6} {'wall [s]':>9} {'wall/s':>7} {'steady/s':>9} {'eff':>5}")
    for w, r in results.items():
        eff = r["steady"] / (w / counts[0] * base["steady"]) if base["steady"] else float("nan")
        print(
            f"{w:>7} {r['trials']:>6} {r['wall_s']:>9.1f} {r['wall']:>7.2f} "
            f"{r['steady']:>9.2f} {eff:>5.2f}"
        )
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
