"""A self-contained HTML report: every table plus the charts as base64 PNG, inline CSS only.

The file references nothing outside itself (no scripts, stylesheets, fonts or images by URL), so
it can be mailed or attached to a submission as is.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping

from grasp_type_bench.bench.formats import cell_text
from grasp_type_bench.bench.tables import Report, Table

__all__ = ["render_html"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 0.3em; font-size: 0.85em; }
th, td { border-bottom: 1px solid #ccc; padding: 0.2em 0.6em; }
th { background: #f2f2f2; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.paper td { color: #666; font-style: italic; }
p.note { color: #555; font-size: 0.8em; margin: 0.1em 0; }
img { max-width: 100%; }
code { background: #f4f4f4; padding: 0 0.2em; }
"""


def _table_html(table: Table) -> str:
    head = "".join(f"<th>{html.escape(c.header)}</th>" for c in table.columns)
    body = []
    for row in table.rows:
        cls = ' class="paper"' if str(row.get("source", "")).startswith("paper") else ""
        cells = "".join(
            f"<td{'' if c.fmt == 'text' else ' class=num'}>"
            f"{html.escape(cell_text(row[c.key], c))}</td>"
            for c in table.columns
        )
        body.append(f"<tr{cls}>{cells}</tr>")
    notes = "".join(f'<p class="note">{html.escape(n)}</p>' for n in table.notes)
    return (
        f'<h2 id="{html.escape(table.name)}">{html.escape(table.title)}</h2>\n'
        f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>\n{notes}\n"
    )


def render_html(
    report: Report, charts_png: Mapping[str, bytes] | None = None, extra_html: str = ""
) -> str:
    """The report as one HTML document.

    Args:
        report: The computed report.
        charts_png: PNG bytes of each chart by name (e.g. ``{"success": b"..."}``), embedded
            after the leaderboard as ``data:`` URIs.
        extra_html: A self-contained HTML fragment placed after the charts (the trial stills
            of :mod:`grasp_type_bench.bench.stills`).
    """
    p = report.protocol
    title = f"grasp-type-bench report: {p.name} v{p.version}"
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p>Protocol hash <code>{p.hash()}</code>; objects: "
        + ", ".join(
            f"{html.escape(report.labels[o])} (<code>{html.escape(o)}</code>)"
            for o in report.object_ids
        )
        + ".</p>",
    ]
    tables = list(report.tables.values())
    if tables:
        parts.append(_table_html(tables[0]))
    for name, png in (charts_png or {}).items():
        data = base64.b64encode(png).decode("ascii")
        parts.append(
            f"<h2>Chart: {html.escape(name)}</h2>"
            f'<img alt="{html.escape(name)} chart" src="data:image/png;base64,{data}">'
        )
    if extra_html:
        parts.append(extra_html)
    parts.extend(_table_html(t) for t in tables[1:])
    parts.append("</body></html>\n")
    return "\n".join(parts)
