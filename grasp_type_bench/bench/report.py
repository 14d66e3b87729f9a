"""Write every report artefact of a results directory: tables, charts and the HTML page."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from grasp_type_bench._atomic import write_text_atomic
from grasp_type_bench.bench.formats import FORMATS, render, render_table
from grasp_type_bench.bench.store import read_results
from grasp_type_bench.bench.tables import Report, build_report

__all__ = ["REPORT_FILES", "ReportFiles", "load_report", "write_report"]

#: File of each whole-report format.
REPORT_FILES: dict[str, str] = {
    "md": "report.md",
    "json": "report.json",
    "latex": "report.tex",
    "csv": "report.csv",
}


@dataclass(frozen=True)
class ReportFiles:
    """What :func:`write_report` wrote, and the report it computed."""

    report: Report
    out_dir: Path
    paths: dict[str, Path]


def load_report(
    results_dir: str | os.PathLike[str], label_overrides: Mapping[str, str] | None = None
) -> Report:
    """Read a results directory and compute its report."""
    return build_report(read_results(results_dir), label_overrides)


def _write(path: Path, text: str) -> Path:
    # a unique temporary name: two report commands on one directory never collide
    return write_text_atomic(path, text)


def write_report(
    results_dir: str | os.PathLike[str],
    out_dir: str | os.PathLike[str] | None = None,
    label_overrides: Mapping[str, str] | None = None,
    plots: bool = True,
    stills: bool = False,
) -> ReportFiles:
    """Compute the report of ``results_dir`` and write it into ``out_dir`` (default: the same).

    Writes ``report.{md,json,tex,csv}`` (all tables; the CSV separates tables with ``# name``
    lines), ``<table>.csv`` per table, with ``plots`` the charts ``success.{png,svg}``,
    ``correct_execution.{png,svg}`` and, with enough trials per object,
    ``success_per_object.{png,svg}`` (:mod:`.plots`), and ``report.html`` (self-contained).
    With ``stills``, the HTML also shows one successful and one failed trial per planner, re-run
    from their records (:mod:`grasp_type_bench.bench.stills`; a few seconds per trial).
    """
    report = load_report(results_dir, label_overrides)
    out = Path(out_dir) if out_dir is not None else Path(results_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for fmt in FORMATS:
        paths[REPORT_FILES[fmt]] = _write(out / REPORT_FILES[fmt], render(report, fmt))
    for name, table in report.tables.items():
        paths[f"{name}.csv"] = _write(out / f"{name}.csv", render_table(table, "csv"))
    charts: dict[str, bytes] = {}
    if plots:
        from grasp_type_bench.bench.plots import chart_names, write_plots

        written = write_plots(report, out)
        paths.update(written)
        charts = {name: written[f"{name}.png"].read_bytes() for name in chart_names(report)}
    from grasp_type_bench.bench.html_report import render_html

    extra = ""
    if stills:
        from grasp_type_bench.bench.stills import render_stills, stills_html

        extra = stills_html(render_stills(results_dir))
    paths["report.html"] = _write(out / "report.html", render_html(report, charts, extra))
    return ReportFiles(report=report, out_dir=out, paths=paths)
