"""Crash safety for real: SIGKILL a running benchmark, resume, lose nothing, duplicate nothing."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bench_helpers import SYNTHETIC, comparable

from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.runner import run_benchmark
from grasp_type_bench.bench.store import RESULTS_FILE, read_results

PROTOCOL = BenchmarkProtocol(
    name="kill-test", version=1, object_ids=("o1", "o2", "o3", "o4"), poses_per_object=3
)
PLANNERS = ["p1", "p2"]
KWARGS = {"p1": {"delay_s": 0.03}, "p2": {"delay_s": 0.03, "lift_p": 0.3}}
N_TRIALS = 4 * 3 * 2 * 2

SCRIPT = """
import sys
from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.runner import run_benchmark
protocol = BenchmarkProtocol.from_json(sys.argv[1])
run_benchmark(protocol, {planners!r}, sys.argv[2], backend=sys.argv[3], workers=2,
              trial_fn={trial_fn!r}, planner_kwargs={kwargs!r})
"""


def _lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


@pytest.mark.parametrize("backend", ["local", "serial"])
def test_sigkill_then_resume(tmp_path: Path, backend: str) -> None:
    out = tmp_path / "run"
    script = SCRIPT.format(planners=PLANNERS, trial_fn=SYNTHETIC, kwargs=KWARGS)
    proc = subprocess.Popen(
        [sys.executable, "-c", script, PROTOCOL.to_json(), str(out), backend],
        start_new_session=True,  # its own process group: the kill takes the workers too
        stderr=subprocess.PIPE,
    )
    results = out / RESULTS_FILE
    deadline = time.monotonic() + 60
    while _lines(results) < 1 + 10 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.01)
    assert proc.poll() is None, (
        f"run ended before the kill: {proc.stderr.read().decode() if proc.stderr else ''}"
    )
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL

    before = read_results(out)
    assert 10 <= len(before.records) < N_TRIALS  # killed mid-run with trials stored

    summary = run_benchmark(
        PROTOCOL, PLANNERS, out, backend="serial", trial_fn=SYNTHETIC, planner_kwargs=KWARGS
    )
    assert summary.n_skipped == len(before.records)
    assert summary.n_run == N_TRIALS - len(before.records)
    after = read_results(out)
    keys = [r.key for r in after.records]
    assert len(keys) == len(set(keys)) == N_TRIALS
    # The records stored before the kill are untouched by the resume.
    assert [r.to_dict() for r in after.records[: len(before.records)]] == [
        r.to_dict() for r in before.records
    ]
    # An uninterrupted run (without the sleep, which changes no outcome) gives the same records.
    no_delay = {p: {k: v for k, v in kw.items() if k != "delay_s"} for p, kw in KWARGS.items()}
    clean = run_benchmark(
        PROTOCOL,
        PLANNERS,
        tmp_path / "clean",
        "serial",
        trial_fn=SYNTHETIC,
        planner_kwargs=no_delay,
    )
    assert clean.n_run == N_TRIALS

    def outcomes(records: list) -> dict:  # the identities differ by design: delay_s is a kwarg
        return {k: {**v, "planner_identity": None} for k, v in comparable(records).items()}

    assert outcomes(list(after.records)) == outcomes(list(read_results(tmp_path / "clean").records))
