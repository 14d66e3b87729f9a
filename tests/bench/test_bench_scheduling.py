"""Work split and progress: object affinity (few scenes per worker), the warm-up-free ETA."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from grasp_type_bench.bench.progress import Eta, format_duration
from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.runner import enumerate_tasks, group_tasks, run_benchmark
from grasp_type_bench.bench.scheduler import AffinityScheduler
from grasp_type_bench.bench.store import read_results
from grasp_type_bench.bench.synthetic import planner_identity, synthetic_trial

PROTOCOL = BenchmarkProtocol(
    name="affinity-test", version=1, object_ids=tuple(f"o{i}" for i in range(8)), poses_per_object=5
)
__all__ = ["planner_identity"]  # the trial function below wraps the synthetic one


def test_each_worker_builds_few_objects_and_every_chunk_runs_once() -> None:
    chunks = group_tasks(enumerate_tasks(PROTOCOL, ["a", "b"], PROTOCOL.object_ids or ()))
    scheduler = AffinityScheduler(chunks)
    given: list[tuple[int, Any]] = []
    worker = 0
    while (chunk := scheduler.next_chunk(worker)) is not None:
        given.append((worker, chunk))
        worker = 1 - worker  # the workers ask in turn
    assert sorted(id(c) for _, c in given) == sorted(id(c) for c in chunks)
    built = [scheduler.built(w) for w in (0, 1)]
    # 8 objects over 2 workers: 4 each, plus at most one helped with at the end
    assert all(len(b) <= 5 for b in built) and built[0] | built[1] == set(PROTOCOL.object_ids or ())
    # a worker keeps to its object: its first 5 chunks are one object's 5 poses
    first = [c[0]["object_id"] for w, c in given if w == 0][:5]
    assert len(set(first)) == 1


def _pid_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    record = synthetic_trial(task)
    record["diagnostics"]["pid"] = os.getpid()
    return record


def test_local_workers_split_the_objects(tmp_path: Path) -> None:
    run_benchmark(PROTOCOL, ["a"], tmp_path, "local", workers=2, trial_fn=_pid_trial)
    records = read_results(tmp_path).records
    assert len(records) == 8 * 5 * 2
    pairs = {(r.diagnostics["pid"], r.object_id) for r in records}
    assert len({pid for pid, _ in pairs}) == 2
    assert len(pairs) <= 8 + 1  # each object on one worker (one may be shared at the end)


def test_eta_leaves_the_warm_up_out() -> None:
    now = [0.0]
    eta = Eta(total=100, warmup=2, clock=lambda: now[0])
    assert eta.text().startswith("ETA estimating")
    for t in (30.0, 31.0):  # the two workers' first trials: imports and scene compiles
        now[0] = t
        eta.update()
    assert eta.remaining_s() is None  # the warm-up is over, nothing measured after it yet
    for t in (31.5, 32.0, 32.5, 33.0):
        now[0] = t
        eta.update()
    assert eta.rate() == 2.0  # 4 trials in 2 s since the warm-up, not 6 in 33 s
    assert eta.remaining_s() == 47.0 and eta.text() == "2.00 trial/s, ETA 0:47"
    assert format_duration(3725) == "1:02:05"
