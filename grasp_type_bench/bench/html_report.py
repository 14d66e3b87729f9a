"""A self-contained HTML report: summary and ranking first, then charts and every table.

The file references nothing outside itself (no scripts, stylesheets, fonts or images by URL), so
it can be mailed or attached to a submission as is. Page order: the summary sentence, the
ranking (the leading row highlighted, ceiling rows greyed, significant comparisons in bold), the
overall success chart, the per-type leaderboard, the remaining charts, the trial stills when
asked for (:mod:`grasp_type_bench.bench.stills`), then the per-object, confusion, failure and
paired tables, and the protocol and objects last.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping
from typing import Any

from grasp_type_bench.bench.formats import cell_text
from grasp_type_bench.bench.ranking import ALPHA
from grasp_type_bench.bench.tables import Column, Report, Table

__all__ = ["render_html"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em 2em; color: #222; max-width: 80em; }
h1 { font-size: 1.35em; margin-bottom: 0.3em; }
h2 { font-size: 1.1em; margin: 1.4em 0 0.3em; }
p.summary { font-size: 1.05em; background: #f3f7fb; border-left: 4px solid #3b73b9;
            padding: 0.6em 0.9em; margin: 0.6em 0 1em; }
table { border-collapse: collapse; margin: 0.5em 0 0.3em; font-size: 0.85em; }
th, td { border-bottom: 1px solid #ccc; padding: 0.2em 0.6em; }
td { white-space: nowrap; }
th { background: #f2f2f2; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.lead td { font-weight: 600; background: #fff8e0; }
tr.ceiling td { color: #777; font-style: italic; }
tr.paper td { color: #666; font-style: italic; }
td.significant { font-weight: 700; }
p.note { color: #555; font-size: 0.8em; margin: 0.1em 0; }
img { max-width: 100%; }
code { background: #f4f4f4; padding: 0 0.2em; }
"""

_CHART_TITLES = {
    "success": "Success, all objects",
    "correct_execution": "Correct execution, all objects",
    "success_per_object": "Success per object",
}


def _row_class(table: Table, row: Mapping[str, Any]) -> str:
    if str(row.get("source", "")).startswith("paper"):
        return ' class="paper"'
    if row.get("rank") == "ceiling":
        return ' class="ceiling"'
    if table.name == "ranking" and row.get("rank") == "1":
        return ' class="lead"'
    return ""


def _cell(column: Column, value: Any) -> str:
    classes = [] if column.fmt == "text" else ["num"]
    if column.fmt == "pvalue" and isinstance(value, float) and value < ALPHA:
        classes.append("significant")
    attr = f' class="{" ".join(classes)}"' if classes else ""
    return f"<td{attr}>{html.escape(cell_text(value, column))}</td>"


def _table_html(table: Table) -> str:
    head = "".join(f"<th>{html.escape(c.header)}</th>" for c in table.columns)
    body = []
    for row in table.rows:
        cells = "".join(_cell(c, row[c.key]) for c in table.columns)
        body.append(f"<tr{_row_class(table, row)}>{cells}</tr>")
    notes = "".join(f'<p class="note">{html.escape(n)}</p>' for n in table.notes)
    return (
        f'<h2 id="{html.escape(table.name)}">{html.escape(table.title)}</h2>\n'
        f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>\n{notes}\n"
    )


def _chart_html(name: str, png: bytes) -> str:
    data = base64.b64encode(png).decode("ascii")
    title = _CHART_TITLES.get(name, name)
    return (
        f'<h2 id="chart-{html.escape(name)}">Chart: {html.escape(title)}</h2>'
        f'<img alt="{html.escape(name)} chart" src="data:image/png;base64,{data}">'
    )


def render_html(
    report: Report, charts_png: Mapping[str, bytes] | None = None, extra_html: str = ""
) -> str:
    """The report as one HTML document.

    Args:
        report: The computed report.
        charts_png: PNG bytes of each chart by name (``success``, ``correct_execution``,
            ``success_per_object``), embedded as ``data:`` URIs.
        extra_html: A self-contained HTML fragment placed after the charts (the trial stills
            of :mod:`grasp_type_bench.bench.stills`).
    """
    p = report.protocol
    title = f"grasp-type-bench report: {p.name} v{p.version}"
    charts = dict(charts_png or {})
    tables = dict(report.tables)
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
    ]
    if report.summary:
        parts.append(f'<p class="summary">{html.escape(report.summary)}</p>')
    for name in ("ranking",):
        if name in tables:
            parts.append(_table_html(tables.pop(name)))
    if "success" in charts:
        parts.append(_chart_html("success", charts.pop("success")))
    if "leaderboard" in tables:
        parts.append(_table_html(tables.pop("leaderboard")))
    parts.extend(_chart_html(name, png) for name, png in charts.items())
    if extra_html:
        parts.append(extra_html)
    parts.extend(_table_html(t) for t in tables.values())
    parts.append(
        f"<h2>Protocol</h2><p>Protocol hash <code>{p.hash()}</code>; objects: "
        + ", ".join(
            f"{html.escape(report.labels[o])} (<code>{html.escape(o)}</code>)"
            for o in report.object_ids
        )
        + ".</p>"
    )
    parts.append("</body></html>\n")
    return "\n".join(parts)
