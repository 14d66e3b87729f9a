"""The ``report`` and ``bench`` commands: as subprocesses like a user runs them, and in-process."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import pytest
from bench_helpers import SYNTHETIC, write_golden_results

from grasp_type_bench.bench.formats import render
from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.report import load_report
from grasp_type_bench.bench.store import ResultStore
from grasp_type_bench.cli import main

GOLDEN = Path(__file__).resolve().parents[1] / "golden"


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "LP_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, "-m", "grasp_type_bench.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=120,
    )


def test_report_command(tmp_path: Path) -> None:
    results = tmp_path / "results"
    write_golden_results(results)
    out = tmp_path / "out"
    proc = _cli(
        "report", str(results), "--format", "md", "--out", str(out), "--no-plots", cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    golden_md = (GOLDEN / "bench_report.md").read_text(encoding="utf-8")
    # the summary sentence first, then the ranking and the per-type leaderboard
    assert proc.stdout == render(load_report(results), "md", ["ranking", "leaderboard"])
    assert proc.stdout.startswith("**Summary.** type-aware leads golden with 75.0 % success")
    assert golden_md.startswith(proc.stdout)
    assert (out / "report.md").read_text(encoding="utf-8") == golden_md
    assert (out / "report.html").is_file() and not (out / "success.png").exists()
    assert f"report written to {out}" in proc.stderr


def test_report_latex_and_label_override(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    results = tmp_path / "results"
    write_golden_results(results)
    argv = [
        "report",
        str(results),
        "--format",
        "latex",
        "--no-plots",
        "--object-label",
        "builtin/mug=Mug",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("% Summary: type-aware leads golden")
    assert "\n% Ranking\n\\begin{tabular}" in out and "% Leaderboard per grasp type" in out
    assert "| Max gel (stand-in) | Mug | All |" in (results / "report.md").read_text(
        encoding="utf-8"
    )


def test_report_missing_results(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", str(tmp_path / "none")]) == 1
    assert capsys.readouterr().err.strip() == (
        f"grasp-type-bench report: error: no benchmark results in {tmp_path / 'none'}: looked for "
        f"{tmp_path / 'none' / 'results.jsonl'}. Run `grasp-type-bench bench --out DIR` first"
    )


def test_bench_command_runs_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ("bench", "--protocol", "smoke", "--planners", "a,b", "--out", str(out),
            "--trial-fn", SYNTHETIC, "--workers", "2", "--no-progress", "--no-plots")  # fmt: skip
    first = _cli(*args, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "8 trials run, 0 already done, of 8" in first.stderr
    assert first.stdout.startswith("**Summary.** ") and "| a | precision |" in first.stdout
    assert (out / "report.html").is_file() and not (out / "success.png").exists()
    again = _cli(*args, "--no-report", "--backend", "serial", cwd=tmp_path)
    assert again.returncode == 0 and "0 trials run, 8 already done, of 8" in again.stderr


def test_bench_refuses_another_protocol(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    smoke = get_protocol("smoke")
    ResultStore.open(
        tmp_path, dataclasses.replace(smoke, version=smoke.version + 1), smoke.object_ids or ()
    ).close()
    argv = [
        "bench",
        "--protocol",
        "smoke",
        "--out",
        str(tmp_path),
        "--trial-fn",
        SYNTHETIC,
        "--no-progress",
    ]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert f"refusing to add results of protocol 'smoke' v{smoke.version}" in err


def test_bench_without_the_trial_module_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["bench", "--protocol", "smoke", "--out", str(tmp_path), "--trial-fn", "no_such_mod:run",
            "--backend", "serial", "--no-progress"]  # fmt: skip
    assert main(argv) == 1
    assert (
        "cannot import 'no_such_mod:run': No module named 'no_such_mod'" in capsys.readouterr().err
    )


def test_auto_protocol_follows_the_ycb_root(monkeypatch: pytest.MonkeyPatch) -> None:
    from grasp_type_bench.bench.cli import resolve_protocol_name
    from grasp_type_bench.paths import ENV_YCB

    ycb = os.environ.get(ENV_YCB, "")
    assert resolve_protocol_name("smoke") == ("smoke", "as requested")
    monkeypatch.delenv(ENV_YCB, raising=False)
    name, why = resolve_protocol_name("auto")
    assert name == "paper-builtin" and f"set {ENV_YCB} to the YCB data root" in why
    if not ycb or not Path(ycb).is_dir():
        pytest.skip(f"{ENV_YCB} does not name a YCB data root")
    monkeypatch.setenv(ENV_YCB, ycb)
    assert resolve_protocol_name("auto")[0] == "paper"


def test_bench_refuses_a_bumped_planner_then_reruns_it(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ("bench", "--protocol", "smoke", "--planners", "a,b", "--out", str(out), "--trial-fn",
            SYNTHETIC, "--backend", "serial", "--no-progress", "--no-report")  # fmt: skip
    assert _cli(*args, cwd=tmp_path).returncode == 0
    bumped = (*args, "--planner-kwargs", '{"a": {"version": "synthetic-2"}}')
    refused = _cli(*bumped, cwd=tmp_path)
    assert refused.returncode == 1 and refused.stdout == ""
    assert "holds 4 trials of planner 'a' identity " in refused.stderr
    assert "version synthetic-1 -> synthetic-2" in refused.stderr
    assert "run again with --rerun-changed" in refused.stderr
    rerun = _cli(*bumped, "--rerun-changed", cwd=tmp_path)
    assert rerun.returncode == 0, rerun.stderr
    assert "4 trials run, 4 already done, of 8" in rerun.stderr
    assert "planner 'a' changed: moved its 4 earlier trials to" in rerun.stderr
