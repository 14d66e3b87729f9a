"""``grasp-type-bench objects`` as a subprocess, from a temporary directory."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from grasp_type_bench.objects import object_set


def _run(args: list[str], tmp_path: Path, **env: str) -> subprocess.CompletedProcess[str]:
    environ = {k: v for k, v in os.environ.items() if k != "GRASP_TYPE_BENCH_YCB"}
    return subprocess.run(
        [sys.executable, "-m", "grasp_type_bench.cli", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**environ, **env},
        timeout=120,
        stdin=subprocess.DEVNULL,
    )


def test_objects_lists_the_paper_set_with_availability(tmp_path: Path) -> None:
    ycb = tmp_path / "ycb"
    (ycb / "006_mustard_bottle" / "google_16k").mkdir(parents=True)
    (ycb / "006_mustard_bottle" / "google_16k" / "textured.obj").write_text("v 0 0 0\n")
    proc = _run(["objects", "--set", "paper"], tmp_path, GRASP_TYPE_BENCH_YCB=str(ycb))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "paper (8 objects)"
    assert lines[1].split() == [
        "object",
        "id",
        "source",
        "mass",
        "kg",
        "size",
        "mm",
        "(x",
        "y",
        "z)",
        "available",
    ]
    rows = {line.split()[0]: line for line in lines[2:10]}
    assert list(rows) == list(object_set("paper"))
    assert rows["006_mustard_bottle"].split()[1:7] == ["ycb", "0.603", "97", "67", "191", "yes"]
    assert rows["019_pitcher_base"].endswith("no (not in root)")
    assert rows["001_chips_can"].split()[1:7] == ["builtin", "0.205", "75", "75", "250", "yes"]


def test_objects_json_and_unset_root(tmp_path: Path) -> None:
    proc = _run(["objects", "--json"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    assert {r["set"] for r in rows} == {"paper", "ycb-train", "builtin-paper", "builtin-train"}
    mustard = next(r for r in rows if r["object_id"] == "006_mustard_bottle")
    assert mustard["available"] == "no ($GRASP_TYPE_BENCH_YCB unset)"
    assert all(r["available"] == "yes" for r in rows if r["source"] == "builtin")


def test_objects_unknown_set_exits_1_with_the_message(tmp_path: Path) -> None:
    proc = _run(["objects", "--set", "builtin-trian"], tmp_path)
    assert proc.returncode == 1
    assert proc.stderr.strip() == (
        "grasp-type-bench objects: error: unknown object set 'builtin-trian'; known sets: paper, "
        "ycb-train, builtin-paper, builtin-train. Did you mean 'builtin-train' or "
        "'builtin-paper' or 'ycb-train'?"
    )
