"""Render report tables as Markdown, CSV, JSON or LaTeX (deterministic text, golden-tested).

Percentages have one decimal, times three, p-values four significant digits. A gap renders as
``—`` with the trials done of those required (LaTeX: ``--``); CSV and JSON carry the raw numbers
(JSON: ``{"missing": true, "n_done", "n_expected", "reason"}`` for a gap).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from typing import Any

from grasp_type_bench.bench.metrics import Missing, Rate
from grasp_type_bench.bench.tables import Column, Report, Table
from grasp_type_bench.errors import ConfigError

__all__ = ["FORMATS", "cell_text", "render", "render_table", "summary_text"]

#: Formats of ``report --format``.
FORMATS: tuple[str, ...] = ("md", "csv", "json", "latex")
GAP = "—"


def _pct(fraction: float) -> str:
    return f"{100.0 * fraction:.1f}"


def cell_text(value: Any, column: Column) -> str:
    """Human-readable text of one cell (Markdown, LaTeX, HTML)."""
    if value is None:
        return GAP
    if isinstance(value, Missing):
        if value.reason == "incomplete":
            return f"{GAP} ({value.n_done}/{value.n_expected})"
        if value.reason == "oracle incomplete":
            return f"{GAP} (oracle {value.n_done}/{value.n_expected})"
        return f"{GAP} ({value.reason})"
    if isinstance(value, Rate):
        if column.fmt == "rate_ci":
            low, high = value.ci
            return f"{_pct(value.value)} [{_pct(low)}, {_pct(high)}]"
        return _pct(value.value)
    if isinstance(value, tuple):
        return "/".join(str(v) for v in value)
    if isinstance(value, float):
        if column.fmt == "seconds":
            return f"{value:.3f}"
        if column.fmt == "pvalue":
            return f"{value:.4g}"
        if column.fmt == "delta":
            return f"{value:+.1f}"
        return f"{value:.1f}"
    return str(value)


def _raw(value: Any) -> Any:
    """JSON value of one cell."""
    if isinstance(value, Missing):
        return {
            "missing": True,
            "n_done": value.n_done,
            "n_expected": value.n_expected,
            "reason": value.reason,
        }
    if isinstance(value, Rate):
        low, high = value.ci
        return {
            "k": value.k,
            "n": value.n,
            "pct": round(100 * value.value, 4),
            "ci_low_pct": round(100 * low, 4),
            "ci_high_pct": round(100 * high, 4),
        }
    if isinstance(value, tuple):
        return list(value)
    if isinstance(value, float):
        return round(value, 6)
    return value


def _csv_cells(value: Any, column: Column) -> list[Any]:
    if column.fmt == "rate_ci":
        if isinstance(value, Rate):
            low, high = value.ci
            return [f"{100 * value.value:.4f}", f"{100 * low:.4f}", f"{100 * high:.4f}"]
        return ["", "", ""]
    if isinstance(value, Missing) or value is None:
        return [""]
    if isinstance(value, Rate):
        return [f"{100 * value.value:.4f}"]
    if isinstance(value, float):
        return [f"{value:.6g}"]
    if isinstance(value, tuple):
        return ["/".join(str(v) for v in value)]
    return [value]


def _csv_headers(column: Column) -> list[str]:
    if column.fmt == "rate_ci":
        return [f"{column.key}_pct", f"{column.key}_ci_low_pct", f"{column.key}_ci_high_pct"]
    if column.fmt in ("rate", "pct"):
        return [f"{column.key}_pct"]
    return [column.key]


def _markdown(table: Table) -> str:
    def esc(text: str) -> str:
        return text.replace("|", "\\|")

    lines = [f"### {table.title}", ""]
    lines.append("| " + " | ".join(esc(c.header) for c in table.columns) + " |")
    lines.append(
        "|" + "|".join(" --- " if c.fmt == "text" else " ---: " for c in table.columns) + "|"
    )
    for row in table.rows:
        lines.append("| " + " | ".join(esc(cell_text(row[c.key], c)) for c in table.columns) + " |")
    if not table.rows:
        lines.append("| " + " | ".join("" for _ in table.columns) + " |")
    lines.append("")
    lines.extend(f"_{note}_  " for note in table.notes)
    return "\n".join(lines).rstrip() + "\n"


def _csv(table: Table) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([h for c in table.columns for h in _csv_headers(c)])
    for row in table.rows:
        writer.writerow([v for c in table.columns for v in _csv_cells(row[c.key], c)])
    return buffer.getvalue()


_LATEX_SPECIALS = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "—": "--",
    "↑": r"$\uparrow$",
    "↓": r"$\downarrow$",
}


def _tex(text: str) -> str:
    return "".join(_LATEX_SPECIALS.get(ch, ch) for ch in text)


def _latex(table: Table) -> str:
    spec = "".join("l" if c.fmt == "text" else "r" for c in table.columns)
    lines = [
        f"% {_tex(table.title)}",
        f"\\begin{{tabular}}{{{spec}}}",
        "\\toprule",
        " & ".join(_tex(c.header) for c in table.columns) + r" \\",
        "\\midrule",
    ]
    for row in table.rows:
        lines.append(" & ".join(_tex(cell_text(row[c.key], c)) for c in table.columns) + r" \\")
    lines.append("\\bottomrule")
    lines.append("\\end{tabular}")
    lines.extend(f"% {_tex(note)}" for note in table.notes)
    return "\n".join(lines) + "\n"


def _json_table(table: Table) -> dict[str, Any]:
    return {
        "title": table.title,
        "columns": [
            {
                "key": c.key,
                "label": c.label,
                "format": c.fmt,
                "metric": c.metric,
                "header": c.header,
            }
            for c in table.columns
        ],
        "rows": [{c.key: _raw(row[c.key]) for c in table.columns} for row in table.rows],
        "notes": list(table.notes),
    }


def _check(fmt: str) -> None:
    if fmt not in FORMATS:
        raise ConfigError(f"unknown report format {fmt!r}; valid: {', '.join(FORMATS)}")


def render_table(table: Table, fmt: str) -> str:
    """One table in ``fmt`` (one of :data:`FORMATS`)."""
    _check(fmt)
    if fmt == "json":
        return json.dumps(_json_table(table), indent=2, ensure_ascii=False) + "\n"
    return {"md": _markdown, "csv": _csv, "latex": _latex}[fmt](table)


def render(report: Report, fmt: str, names: Sequence[str] | None = None) -> str:
    """Several tables of a report in ``fmt`` (default: all, in report order), summary first.

    JSON gives one object (protocol, hash, objects, summary, tables); CSV starts with a
    ``# summary: ...`` line and separates tables with a ``# name`` line; Markdown starts with the
    summary paragraph and LaTeX with it as a comment, both separating tables with a blank line.
    """
    _check(fmt)
    chosen = [report.tables[n] for n in (names or list(report.tables))]
    if fmt == "json":
        payload = {
            "report_version": 2,
            "protocol": report.protocol.to_dict(),
            "protocol_hash": report.protocol.hash(),
            "objects": {oid: report.labels[oid] for oid in report.object_ids},
            "summary": report.summary,
            "tables": {t.name: _json_table(t) for t in chosen},
        }
        return json.dumps(payload, indent=2, ensure_ascii=False) + "\n"
    if fmt == "csv":
        return f"# summary: {report.summary}\n" + "\n".join(
            f"# {t.name}\n{_csv(t)}" for t in chosen
        )
    return summary_text(report, fmt) + "\n".join(render_table(t, fmt) for t in chosen)


def summary_text(report: Report, fmt: str) -> str:
    """The report's summary sentence as the first lines of a ``md`` or ``latex`` document."""
    _check(fmt)
    if not report.summary:
        return ""
    if fmt == "latex":
        return f"% Summary: {_tex(report.summary)}\n\n"
    if fmt == "md":
        return f"**Summary.** {report.summary}\n\n"
    return report.summary + "\n"
