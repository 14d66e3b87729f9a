"""Workers die with their parent: ``kill -9`` of the bench process alone leaves no process behind.

Only the main process is killed (not its process group, as a shell's ``kill -9 PID`` or an OOM
kill does); its worker processes and the multiprocessing resource tracker must be gone within
a few seconds, and the stored trials are intact.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest

from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.store import RESULTS_FILE, read_results
from grasp_type_bench.bench.synthetic import synthetic_trial

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")

PROTOCOL = BenchmarkProtocol(
    name="orphan-test", version=1, object_ids=("o1", "o2", "o3", "o4"), poses_per_object=4
)
SCRIPT = """
import sys
from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.runner import run_benchmark
run_benchmark(BenchmarkProtocol.from_json(sys.argv[1]), ["p"], sys.argv[2], backend="local",
              workers=2, trial_fn="test_bench_worker_death:slow_trial")
"""


def slow_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    """Quick on pose 0, then a minute per trial: the workers are busy, not waiting on the pipe,
    when their parent dies (a worker blocked on the pipe would notice the parent's end anyway)."""
    if task["pose_index"] > 0:
        time.sleep(60)
    return synthetic_trial(task)


def _stat(pid: int) -> tuple[int, str] | None:
    """(parent pid, start time) of a live process, or None when it is gone (or a zombie)."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2 :].split()
    if fields[0] == "Z":
        return None
    return int(fields[1]), fields[19]


def _children(pid: int) -> dict[int, str]:
    out = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            stat = _stat(int(entry.name))
            if stat is not None and stat[0] == pid:
                out[int(entry.name)] = stat[1]
    return out


def test_kill_9_of_the_bench_leaves_no_worker_or_resource_tracker(tmp_path: Path) -> None:
    out = tmp_path / "run"
    here = str(Path(__file__).resolve().parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([here, os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, PROTOCOL.to_json(), str(out)],
        start_new_session=True,  # so that the test's own process group is never signalled
        env=env,
    )
    results = out / RESULTS_FILE
    deadline = time.monotonic() + 60
    children: dict[int, str] = {}
    while time.monotonic() < deadline and proc.poll() is None:
        children = _children(proc.pid)
        # two workers and the resource tracker, and the header and the four quick trials stored
        # (waiting for only three raced with the fourth, still in its worker's pipe)
        if len(children) >= 3 and results.exists() and results.read_bytes().count(b"\n") > 4:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before the kill"
    assert len(children) >= 3, f"expected 2 workers and the resource tracker, got {children}"
    os.kill(proc.pid, signal.SIGKILL)  # the main process only
    proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    alive = children
    while alive and time.monotonic() < deadline:
        alive = {pid: t for pid, t in children.items() if (_stat(pid) or (0, ""))[1] == t}
        time.sleep(0.1)
    for pid in alive:  # clean up before failing
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"processes outlived the killed bench: {sorted(alive)}"
    assert len(read_results(out).records) == 2 * 2  # pose 0 of the two workers' first objects
