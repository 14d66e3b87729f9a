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
def results_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("golden")
    write_golden_results(out)
    return out


@pytest.fixture(scope="module")
def report(results_dir: Path) -> Report:
    return build_report(read_results(results_dir))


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
    # its power row also lacks one pitcher pose.
    assert report.cells[("my-planner", "power", "Pitcher")].success == Missing(1, 2)
    assert isinstance(report.cells[("heuristic", "precision", "All")].success, Rate)
    md = render_table(report.tables["leaderboard"], "md")
    assert "| — | my-planner | precision | — (16/18) |" in md  # and not ranked


def test_ranking_order_ceiling_and_achievable(report: Report, results_dir: Path) -> None:
    ranking = report.ranking
    assert ranking is not None
    assert ranking.order == ("type-aware", "type-free", "heuristic", "my-planner", "oracle")
    assert [r.rank for r in ranking.rows] == [1, 2, 3, None, None]
    assert ranking.privileged == ("oracle",) and ranking.rows[-1].ceiling
    # achievable cells are the oracle's successes; each row's success is counted on those only
    records = read_results(results_dir).records
    cells = {(r.object_id, r.pose_index, r.requested_type) for r in records
             if r.planner == "oracle" and r.success}  # fmt: skip
    assert ranking.achievable == cells and 0 < len(cells) < 36
    for row in ranking.ranked():
        on = [r for r in records if r.planner == row.planner
              and (r.object_id, r.pose_index, r.requested_type) in cells]  # fmt: skip
        assert row.achievable == Rate(sum(r.success for r in on), len(cells))
    # adjacent rows are compared on their 36 paired trials (2 types x 9 objects x 2 poses)
    first = ranking.rows[0].vs_next
    assert first is not None and (first.planner_a, first.planner_b) == ("type-aware", "type-free")
    assert first.n_pairs == 36 and ranking.rows[2].vs_next is None
    assert report.summary.startswith("type-aware leads golden with 75.0 % success")


def test_stand_ins_are_labelled_as_stand_ins(report: Report) -> None:
    assert report.labels["builtin/juice_box"] == "Juice box (stand-in)"
    assert report.labels["001_chips_can"] == "Pringles (stand-in)"  # a generated cylinder
    assert report.labels["006_mustard_bottle"] == "Mustard"  # the YCB scan itself
    assert report.labels["builtin/mug"] == "builtin/mug"


def test_json_is_machine_readable(report: Report) -> None:
    data = json.loads(render(report, "json"))
    assert data["protocol_hash"] == report.protocol.hash()
    assert list(data["objects"]) == list(GOLDEN_IDS)
    row = data["tables"]["leaderboard"]["rows"][0]
    assert row["planner"] == "type-aware" and row["success"]["n"] == 18
    headers = [c["header"] for c in data["tables"]["leaderboard"]["columns"]]
    assert headers[3] == "success % [95% CI] ↑" and "planning time [s] ↓" in headers
    assert data["summary"] == report.summary
    assert data["tables"]["ranking"]["rows"][0]["rank"] == "1"


def test_paper_columns_follow_the_figures(report: Report) -> None:
    assert report.columns() == [
        "Lego", "Mustard", "Pitcher", "Pringles (stand-in)", "Soft scrub", "Toy plane",
        "Juice box (stand-in)", "Max gel (stand-in)", "builtin/mug", "All",
    ]  # fmt: skip


def test_unknown_format(report: Report) -> None:
    with pytest.raises(
        ConfigError, match="unknown report format 'html'; valid: md, csv, json, latex"
    ):
        render(report, "html")
