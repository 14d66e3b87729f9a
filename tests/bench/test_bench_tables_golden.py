"""Golden report tables: md, csv, json and latex of a fixed synthetic record set, compared exactly.

Regenerate (after checking the diff by hand) with GRASP_TYPE_BENCH_UPDATE_GOLDEN=1.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from bench_helpers import GOLDEN_IDS, write_golden_results

from grasp_type_bench.bench.formats import render, render_table
from grasp_type_bench.bench.metrics import Missing, Rate
from grasp_type_bench.bench.store import read_results
from grasp_type_bench.bench.tables import Report, build_report
from grasp_type_bench.errors import ConfigError

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
EXTENSIONS = {"md": "md", "csv": "csv", "json": "json", "latex": "tex"}


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Report:
    out = tmp_path_factory.mktemp("golden")
    write_golden_results(out)
    return build_report(read_results(out))


@pytest.mark.parametrize("fmt", sorted(EXTENSIONS))
def test_golden_output(report: Report, fmt: str) -> None:
    path = GOLDEN / f"bench_report.{EXTENSIONS[fmt]}"
    text = render(report, fmt)
    if os.environ.get("GRASP_TYPE_BENCH_UPDATE_GOLDEN") == "1":
        path.write_text(text, encoding="utf-8")
    assert text == path.read_text(encoding="utf-8")


def test_gaps_are_gaps(report: Report) -> None:
    # my-planner never ran the mug: its mug column and its "All" are gaps, not averages.
    assert report.cells[("my-planner", "precision", "builtin/mug")].success == Missing(0, 2)
    assert report.cells[("my-planner", "precision", "All")].success == Missing(16, 18)
    # heuristic power lacks one pitcher pose.
    assert report.cells[("heuristic", "power", "Pitcher")].success == Missing(1, 2)
    assert isinstance(report.cells[("heuristic", "precision", "All")].success, Rate)
    md = render_table(report.tables["leaderboard"], "md")
    assert "| my-planner | precision | — (16/18) |" in md


def test_json_is_machine_readable(report: Report) -> None:
    data = json.loads(render(report, "json"))
    assert data["protocol_hash"] == report.protocol.hash()
    assert list(data["objects"]) == list(GOLDEN_IDS)
    row = data["tables"]["leaderboard"]["rows"][0]
    assert row["planner"] == "type-aware" and row["success"]["n"] == 18
    assert data["tables"]["leaderboard"]["columns"][2]["header"] == "success % [95% CI] ↑"
    assert data["tables"]["leaderboard"]["columns"][6]["header"] == "planning time [s] ↓"


def test_paper_columns_follow_the_figures(report: Report) -> None:
    assert report.columns() == [
        "Lego", "Mustard", "Pitcher", "Pringles", "Soft scrub", "Toy plane", "Juice box",
        "Max gel", "builtin/mug", "All",
    ]  # fmt: skip
    assert report.planners == ("type-aware", "heuristic", "my-planner")


def test_unknown_format(report: Report) -> None:
    with pytest.raises(
        ConfigError, match="unknown report format 'html'; valid: md, csv, json, latex"
    ):
        render(report, "html")
