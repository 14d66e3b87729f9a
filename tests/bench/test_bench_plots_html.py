"""Charts (PNG, SVG) and the self-contained HTML report."""

from __future__ import annotations

import re
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
from bench_helpers import SYNTHETIC, write_golden_results
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from grasp_type_bench.bench.plots import chart_names, planner_colors, plot_metric, plot_per_object
from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.report import write_report
from grasp_type_bench.bench.runner import run_benchmark
from grasp_type_bench.bench.store import read_results
from grasp_type_bench.bench.tables import build_report

LARGE = BenchmarkProtocol(
    name="large-test",
    version=1,
    object_ids=("builtin/mustard_bottle", "builtin/orange_juice_box"),
    poses_per_object=25,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    results = tmp_path_factory.mktemp("results")
    write_golden_results(results)
    out = tmp_path_factory.mktemp("report")
    return write_report(results, out).paths


def test_charts_written(written: dict[str, Path]) -> None:
    for metric in ("success", "correct_execution"):
        png = written[f"{metric}.png"].read_bytes()
        assert png.startswith(PNG_MAGIC) and len(png) > 20_000
        svg = ET.parse(written[f"{metric}.svg"]).getroot()
        assert svg.tag.endswith("svg")
        # Bars, hatches, value labels and markers: the chart is not empty (8 bars, 2 gaps).
        assert len(list(svg.iter("{http://www.w3.org/2000/svg}path"))) > 40


def test_every_file_written(written: dict[str, Path]) -> None:
    names = set(written)
    assert {"report.md", "report.json", "report.tex", "report.csv", "report.html"} <= names
    assert {f"{t}.csv" for t in ("leaderboard", "per_object_success", "paired")} <= names
    assert all(p.stat().st_size > 0 for p in written.values())


def test_html_is_self_contained(written: dict[str, Path]) -> None:
    page = written["report.html"].read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert not re.search(r"https?://|<script|<link|@import|url\(", page)
    sources = re.findall(r'src="([^"]*)"', page)
    assert len(sources) == 2 and all(s.startswith("data:image/png;base64,") for s in sources)
    assert page.count("<table>") == 8
    assert "Leaderboard" in page and "— (16/18)" in page


def test_html_opens_with_the_summary_and_the_ranking(written: dict[str, Path]) -> None:
    page = written["report.html"].read_text(encoding="utf-8")
    body = page[page.index("<body>") :]
    summary, ranking = body.index('<p class="summary">type-aware leads'), body.index('id="ranking"')
    assert summary < ranking < body.index('id="chart-success"') < body.index('id="leaderboard"')
    assert body.index("<table>") > ranking  # no table before the ranking
    assert '<tr class="lead"><td>1</td><td>type-aware</td>' in page
    assert '<tr class="ceiling"><td>ceiling</td><td>oracle</td>' in page


def _bar_colors(fig: Figure) -> set[str]:
    ax = fig.axes[0]
    return {to_hex(p.get_facecolor()) for p in ax.patches if isinstance(p, Rectangle)}


def test_one_colour_per_planner_and_a_legend_of_what_is_drawn() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        write_golden_results(Path(tmp))
        report = build_report(read_results(tmp))
    colors = planner_colors(report)
    assert len(set(colors.values())) == len(colors)  # one colour per planner
    assert "black" not in colors.values() and colors["oracle"] == "0.80"  # the ceiling is grey
    for metric in ("success", "correct_execution"):
        fig = plot_metric(report, metric)
        try:
            # every bar has its planner's colour: no series falls back to matplotlib's default
            assert _bar_colors(fig) <= {to_hex(c) for c in colors.values()}
            handles = fig.legends[0].legend_handles
            labels = [t.get_text() for t in fig.legends[0].get_texts()]
            assert labels == ["precision (requested)", "power (requested)", "paper (real robot)"]
            # the type entries show the type's hatch on white, not a colour of their own
            assert [h.get_hatch() for h in handles[:2]] == ["////", ""]
            assert {to_hex(h.get_facecolor()) for h in handles[:2]} == {"#ffffff"}
            # no error bars at n = 18 per bar (below MIN_N_FOR_CI): no whiskers to 43 %
            assert not fig.axes[0].collections
        finally:
            plt.close(fig)
    assert plot_per_object(report) is None  # 2 trials per bar: the table carries the numbers


def test_per_object_chart_and_error_bars_with_enough_trials(tmp_path: Path) -> None:
    kwargs = {"a": {"lift_p": 0.6}, "b": {"lift_p": 0.3}}
    run_benchmark(LARGE, list(kwargs), tmp_path, "serial", trial_fn=SYNTHETIC,
                  planner_kwargs=kwargs)  # fmt: skip
    report = build_report(read_results(tmp_path))
    assert chart_names(report) == ["success", "correct_execution", "success_per_object"]
    fig = plot_metric(report, "success")
    try:
        assert len(fig.axes[0].collections) == 4  # a thin CI per bar (n = 50 >= 20)
    finally:
        plt.close(fig)
    per_object = plot_per_object(report)
    assert per_object is not None
    try:
        labels = [t.get_text() for t in per_object.axes[0].get_xticklabels()]
        assert labels == ["Mustard (stand-in)", "Juice box (stand-in)"]
        assert _bar_colors(per_object) == {to_hex(c) for c in planner_colors(report).values()}
    finally:
        plt.close(per_object)
