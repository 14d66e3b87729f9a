"""Typos stop a command before any work starts: non-zero exit, one line on stderr naming the
problem (with a did-you-mean where one fits), no results directory left behind, quickly.

Each case runs as a subprocess, as a user types it. The issue's target is under 2 s per case on
an idle machine; the assert is generous because the suite runs next to other jobs (the measured
times are in docs/benchmark.md).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from grasp_type_bench.paths import ENV_YCB
from grasp_type_bench.preflight import parse_object_ids

#: Generous bound per case [s] (the target is 2 s on an idle machine).
LIMIT_S = 15.0
SHOW = ["show", "--protocol", "paper-builtin", "--type", "power", "--out", "t.gif"]
CASES = {
    "bench-planner": (
        ["bench", "--planners", "heuristc"],
        "unknown planner 'heuristc'; did you mean 'heuristic'?",
    ),
    "bench-protocol": (
        ["bench", "--protocol", "papr"],
        "unknown benchmark protocol 'papr'; available: paper, paper-builtin,",
    ),
    "bench-ycb-missing": (
        ["bench", "--protocol", "paper"],
        "the YCB data root is not set (needed for '073-a_lego_duplo')",
    ),
    "bench-kwargs-key": (
        ["bench", "--planners", "heuristic", "--planner-kwargs", '{"heuristic": {"standof": 1}}'],
        "unknown heuristic planner option(s) ['standof']",
    ),
    "bench-kwargs-key-learned": (
        ["bench", "--planner-kwargs", '{"type-free": {"prior": 1}}'],
        "(did you mean 'prior' -> 'prior_weight'?)",
    ),
    "bench-kwargs-planner": (
        ["bench", "--planners", "heuristic", "--planner-kwargs", '{"type-free": {}}'],
        "--planner-kwargs names planners that are not run: ['type-free']",
    ),
    "bench-kwargs-json": (
        ["bench", "--planner-kwargs", "notjson"],
        "--planner-kwargs is not valid JSON: Expecting value: line 1 column 1 (char 0) "
        "(got 'notjson')",
    ),
    "bench-object": (
        ["bench", "--protocol", "paper-builtin", "--objects", "builtin/mustard"],
        "object 'builtin/mustard' is not in protocol 'paper-builtin'. Did you mean "
        "'builtin/mustard_bottle'",
    ),
    "collect-objects": (
        ["collect", "--objects", "ycb-trian", "--out", "results"],
        "--objects: 'ycb-trian' is neither an object set",
    ),
    "collect-object-id": (
        ["collect", "--objects", "006_mustard_botle", "--out", "results"],
        "Did you mean '006_mustard_bottle'",
    ),
    "collect-ycb-missing": (
        ["collect", "--objects", "ycb-train", "--out", "results"],
        "the YCB data root is not set",
    ),
    "collect-heuristic-json": (
        ["collect", "--heuristic", "{thumb_j0: 1}", "--out", "results"],
        "--heuristic is not valid JSON: Expecting property name enclosed in double quotes",
    ),
    "collect-heuristic-key": (
        ["collect", "--heuristic", '{"thumb": 0.6}', "--out", "results"],
        "unknown heuristic planner option(s) ['thumb']",
    ),
    "train-data": (
        ["train", "--data", "nodata", "--out", "results/m.npz"],
        "--data 'nodata' does not exist",
    ),
    "report-dir": (["report", "results"], "no benchmark results in results"),
    "show-planner": (
        [*SHOW, "--planner", "heuristc", "--object", "builtin/mustard_bottle"],
        "did you mean 'heuristic'?",
    ),
    "show-object": (
        [*SHOW, "--planner", "heuristic", "--object", "builtin/mug"],
        "object 'builtin/mug' is not in protocol 'paper-builtin'",
    ),
    "show-suffix": (
        [*SHOW[:-1], "t.avi", "--planner", "heuristic", "--object", "builtin/mug"],
        "video file 't.avi' must end in .mp4 or .gif",
    ),
    "check-planner": (["check-planner", "type-awre"], "did you mean 'type-aware'?"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_typo_fails_fast_with_one_line(case: str, tmp_path: Path) -> None:
    argv, expected = CASES[case]
    env = {k: v for k, v in os.environ.items() if k != ENV_YCB}
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "grasp_type_bench.cli", *argv],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=120,
    )
    elapsed = time.perf_counter() - start
    assert proc.returncode != 0, proc.stdout
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"grasp-type-bench {argv[0]}: error: "), lines[0]
    assert expected in lines[0]
    assert list(tmp_path.iterdir()) == []  # no results directory, no file
    assert elapsed < LIMIT_S, f"{case}: {elapsed:.2f} s"


def test_collect_objects_accepts_a_set_one_id_or_several() -> None:
    assert parse_object_ids("006_mustard_bottle") == ("006_mustard_bottle",)
    assert parse_object_ids("builtin/mug, 006_mustard_bottle") == (
        "builtin/mug",
        "006_mustard_bottle",
    )
    assert len(parse_object_ids("builtin-train")) > 1
