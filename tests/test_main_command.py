"""The README's main command, reduced: `grasp-type-bench bench` on the `smoke-lift` protocol
(trials that reach the close, the lift and the judgment), as a user runs it (subprocess, from a
temporary directory), with the bundled models."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path


def test_main_command_reduced(tmp_path: Path) -> None:
    out = tmp_path / "results"
    env = dict(os.environ)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "grasp_type_bench.cli",
            "bench",
            "--protocol",
            "smoke-lift",
            "--out",
            str(out),
            "--no-plots",
            "--workers",
            "2",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    # the leaderboard lists every default planner for both grasp types, next to the paper's numbers
    for planner in ("type-aware", "type-free", "heuristic"):
        for gtype in ("precision", "power"):
            assert f"| {planner} | {gtype} |" in proc.stdout, proc.stdout
    assert "paper success %" in proc.stdout
    records = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines() if x]
    trials = [r for r in records if "planner" in r]
    assert len(trials) == 3 * 2 * 3  # planners x types x (3 objects x 1 pose)
    # the trials get to the judgment: the heuristic lifts the mustard bottle with a power grasp
    lifted = {(r["planner"], r["requested_type"], r["object_id"]) for r in trials if r["success"]}
    assert ("heuristic", "power", "builtin/mustard_bottle") in lifted
    assert any(r["failure_reason"] in ("lift_failed", "no_contact", "wrong_type") for r in trials)
    assert (out / "report.md").exists() and (out / "report.html").exists()
