"""Charts (PNG, SVG) and the self-contained HTML report."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from bench_helpers import write_golden_results

from grasp_type_bench.bench.report import write_report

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
        # One bar (a path with a hatch or fill) per present cell at least: the chart is not empty.
        assert len(list(svg.iter("{http://www.w3.org/2000/svg}path"))) > 100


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
    assert page.count("<table>") == 7
    assert "Leaderboard" in page and "— (16/18)" in page
