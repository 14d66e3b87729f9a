"""Runner: task enumeration, grouping, resume, errors; backends give identical records."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
from bench_helpers import SYNTHETIC, comparable

from grasp_type_bench.bench.backends import THREAD_ENV
from grasp_type_bench.bench.errors import BenchmarkRunError
from grasp_type_bench.bench.protocol import BenchmarkProtocol, get_protocol
from grasp_type_bench.bench.runner import enumerate_tasks, group_tasks, run_benchmark, task_key
from grasp_type_bench.bench.store import read_results
from grasp_type_bench.bench.synthetic import planner_identity, synthetic_trial
from grasp_type_bench.errors import ConfigError

PROTOCOL = BenchmarkProtocol(
    name="runner-test",
    version=1,
    object_ids=("o1", "o2", "o3"),
    poses_per_object=2,
    trials_per_cell=2,
)
PLANNERS = ["p1", "p2"]
# The trial functions of this module wrap the synthetic one, so their planners have its identity
# (the runner looks for `planner_identity` in a trial function's module).
__all__ = ["planner_identity"]


def test_enumeration_covers_every_trial_once_with_shared_pose_seeds() -> None:
    tasks = enumerate_tasks(PROTOCOL, PLANNERS, ("o1", "o2", "o3"))
    assert len(tasks) == 3 * 2 * 2 * 2 * 2
    assert len({task_key(t) for t in tasks}) == len(tasks)
    by_pose: dict[tuple[str, int], set[int]] = {}
    for t in tasks:
        by_pose.setdefault((t["object_id"], t["pose_index"]), set()).add(t["pose_seed"])
    assert all(len(seeds) == 1 for seeds in by_pose.values())  # every planner, same pose
    assert len({next(iter(s)) for s in by_pose.values()}) == 6
    assert tasks[0]["protocol_hash"] == PROTOCOL.hash()


def test_grouping_by_object_and_pose() -> None:
    tasks = enumerate_tasks(PROTOCOL, PLANNERS, ("o1", "o2", "o3"))
    chunks = group_tasks(tasks)
    assert len(chunks) == 6 and all(len(c) == 8 for c in chunks)
    assert all(len({(t["object_id"], t["pose_index"]) for t in c}) == 1 for c in chunks)
    split = group_tasks(tasks[:8], min_chunks=3)  # one (object, pose): halved for 3 workers
    assert [len(c) for c in split] == [2, 2, 4]
    assert [t for c in split for t in c] == tasks[:8]


def test_resume_skips_done_trials(tmp_path: Path) -> None:
    first = run_benchmark(PROTOCOL, ["p1"], tmp_path, "serial", trial_fn=SYNTHETIC, objects=["o2"])
    assert (first.n_tasks, first.n_run, first.n_skipped) == (8, 8, 0)
    second = run_benchmark(PROTOCOL, PLANNERS, tmp_path, "serial", trial_fn=SYNTHETIC)
    assert (second.n_tasks, second.n_run, second.n_skipped) == (48, 40, 8)
    again = run_benchmark(PROTOCOL, PLANNERS, tmp_path, "serial", trial_fn=SYNTHETIC)
    assert (again.n_run, again.n_skipped) == (0, 48)
    assert len(read_results(tmp_path).records) == 48


def test_progress_bar_only_when_asked(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    smoke = get_protocol("smoke")
    run_benchmark(smoke, ["p"], tmp_path / "quiet", "serial", trial_fn=SYNTHETIC)
    assert capsys.readouterr() == ("", "")  # the library prints nothing by default
    run_benchmark(smoke, ["p"], tmp_path / "bar", "serial", trial_fn=SYNTHETIC, progress=True)
    captured = capsys.readouterr()
    assert captured.out == "" and "4/4" in captured.err and "trial/s" in captured.err


def test_unknown_object_and_bad_planners(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"objects \['o9'\] are not in the protocol"):
        run_benchmark(PROTOCOL, PLANNERS, tmp_path, "serial", trial_fn=SYNTHETIC, objects=["o9"])
    with pytest.raises(ConfigError, match="planners must be distinct names"):
        run_benchmark(PROTOCOL, ["p1", "p1"], tmp_path, "serial", trial_fn=SYNTHETIC)
    with pytest.raises(
        ConfigError, match="unknown backend 'locl'; valid: local, ray, serial; did you mean 'local'"
    ):
        run_benchmark(PROTOCOL, PLANNERS, tmp_path, "locl", trial_fn=SYNTHETIC)


def _failing_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    if task["object_id"] == "o2" and task["pose_index"] == 1 and task["planner"] == "p2":
        raise RuntimeError("planner exploded")
    return synthetic_trial(task)


def _mislabelled_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    return synthetic_trial({**task, "pose_index": task["pose_index"] + 1})


def test_trial_error_stops_the_run_and_keeps_finished_trials(tmp_path: Path) -> None:
    with pytest.raises(BenchmarkRunError, match="planner exploded") as info:
        run_benchmark(PROTOCOL, PLANNERS, tmp_path, "serial", trial_fn=_failing_trial)
    assert "raised; 28 finished trials are stored" in str(info.value)
    assert (
        len(read_results(tmp_path).records) == 28
    )  # o1 (16) + o2 pose 0 (8) + p1 of o2 pose 1 (4)
    done = run_benchmark(PROTOCOL, PLANNERS, tmp_path, "serial", trial_fn=synthetic_trial)
    assert (done.n_skipped, done.n_run) == (28, 20)


def test_mislabelled_record_is_refused(tmp_path: Path) -> None:
    with pytest.raises(BenchmarkRunError, match="returned a record for"):
        run_benchmark(get_protocol("smoke"), ["p"], tmp_path, "serial", trial_fn=_mislabelled_trial)


def test_local_processes_match_serial(tmp_path: Path) -> None:
    run_benchmark(PROTOCOL, PLANNERS, tmp_path / "serial", "serial", trial_fn=SYNTHETIC)
    summary = run_benchmark(
        PROTOCOL, PLANNERS, tmp_path / "local", "local", workers=2, trial_fn=SYNTHETIC
    )
    assert summary.n_run == 48
    serial = comparable(list(read_results(tmp_path / "serial").records))
    assert comparable(list(read_results(tmp_path / "local").records)) == serial


def test_ray_matches_serial(tmp_path: Path) -> None:
    ray = pytest.importorskip(
        "ray", reason="ray is not installed (pip install 'grasp-type-bench[ray]')"
    )
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    except Exception as exc:  # pragma: no cover - depends on the machine
        pytest.skip(f"a local Ray cluster could not start: {exc}")
    try:
        summary = run_benchmark(PROTOCOL, PLANNERS, tmp_path / "ray", "ray", trial_fn=SYNTHETIC)
    finally:
        ray.shutdown()
    assert summary.n_run == 48
    run_benchmark(PROTOCOL, PLANNERS, tmp_path / "serial", "serial", trial_fn=SYNTHETIC)
    serial = comparable(list(read_results(tmp_path / "serial").records))
    assert comparable(list(read_results(tmp_path / "ray").records)) == serial


def _dying_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    if task["object_id"] == "o3":
        os._exit(3)  # what a segfault in native code looks like to the pool
    return synthetic_trial(task)


def test_worker_death_is_reported_and_finished_trials_kept(tmp_path: Path) -> None:
    with pytest.raises(BenchmarkRunError, match="a benchmark worker process died"):
        run_benchmark(PROTOCOL, PLANNERS, tmp_path, "local", workers=1, trial_fn=_dying_trial)
    assert len(read_results(tmp_path).records) == 32  # o1 and o2 ran before o3 killed the worker


def test_paper_protocol_has_the_papers_240_trials() -> None:
    from grasp_type_bench.bench.runner import resolve_object_ids

    paper = get_protocol("paper")
    tasks = enumerate_tasks(
        paper, ["type-aware", "type-free", "heuristic"], resolve_object_ids(paper)
    )
    assert len(tasks) == 240 and len(group_tasks(tasks)) == 40


def _environ_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    record = synthetic_trial(task)
    # The environment this worker process was started with, before any import ran in it.
    with open("/proc/self/environ", "rb") as fh:
        start_env = dict(
            item.decode().split("=", 1) for item in fh.read().split(b"\0") if b"=" in item
        )
    record["diagnostics"]["start_env"] = {k: start_env.get(k) for k in THREAD_ENV}
    return record


@pytest.mark.skipif(not os.path.exists("/proc/self/environ"), reason="needs Linux /proc")
def test_workers_start_with_one_thread_per_math_library(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for key in THREAD_ENV:
        monkeypatch.delenv(key, raising=False)
    smoke = get_protocol("smoke")
    run_benchmark(smoke, ["p"], tmp_path, "local", workers=2, trial_fn=_environ_trial)
    records = read_results(tmp_path).records
    assert len(records) == 4
    assert all(r.diagnostics["start_env"] == THREAD_ENV for r in records)
    assert all(key not in os.environ for key in THREAD_ENV)  # the parent's env is restored
