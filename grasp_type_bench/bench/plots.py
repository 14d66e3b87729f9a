"""Bar charts like the paper's two figures: a metric per object (and "All") per planner and type.

One bar per (planner, type) row of ours, with its Wilson 95 % CI as an error bar and the paper's
real-robot value as a black tick where the paper has one. Missing cells get no bar, only a small
"n/a" mark: a gap, never a partial average. Colours and hatches follow the paper's figures.
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless; must precede pyplot
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from grasp_type_bench.bench.metrics import METRICS, Missing, Rate
from grasp_type_bench.bench.paper_results import (
    PAPER_CORRECT_EXECUTION,
    PAPER_ROW_LEGENDS,
    PAPER_SUCCESS,
    paper_value,
)
from grasp_type_bench.bench.tables import Report

__all__ = ["PLOT_METRICS", "figure_bytes", "plot_metric", "write_plots"]

#: Metrics that get a chart: name -> (y label, paper table).
PLOT_METRICS = {
    "success": ("Success rate (%)", PAPER_SUCCESS),
    "correct_execution": ("Correct execution rate (%)", PAPER_CORRECT_EXECUTION),
}

# The paper's figure styles, in legend order (fig:real_suc_rate).
_PAPER_STYLES = {
    ("type-aware", "precision"): ("red", "////"),
    ("type-aware", "power"): ("green", "\\\\\\\\"),
    ("type-free", "precision"): ("blue", "---"),
    ("type-free", "power"): ("yellow", "xxx"),
    ("heuristic", "precision"): ("black", ""),
    ("heuristic", "power"): ("orange", "+++"),
}
_OTHER_COLORS = ("tab:purple", "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan")


def _rows(report: Report) -> list[tuple[str, str]]:
    return [(p, t) for p in report.planners for t in report.protocol.grasp_types]


def _legend(planner: str, gtype: str) -> str:
    return PAPER_ROW_LEGENDS.get((planner, gtype), f"{planner} {gtype}")


def plot_metric(report: Report, metric: str) -> Figure:
    """A grouped bar chart of ``metric`` (a key of :data:`PLOT_METRICS`)."""
    ylabel, paper = PLOT_METRICS[metric]
    labels = report.columns()
    rows = _rows(report)
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(labels) + 1.5), 3.4), layout="constrained")
    width = 0.8 / max(1, len(rows))
    others = iter(_OTHER_COLORS * (1 + len(rows) // len(_OTHER_COLORS)))
    for i, (planner, gtype) in enumerate(rows):
        color, hatch = _PAPER_STYLES.get((planner, gtype), (next(others), ""))
        xs, heights, lows, highs, gaps, refs = [], [], [], [], [], []
        for j, label in enumerate(labels):
            x = j - 0.4 + width * (i + 0.5)
            value = getattr(report.cells[(planner, gtype, label)], metric)
            if isinstance(value, Rate):
                low, high = value.ci
                xs.append(x)
                heights.append(100 * value.value)
                lows.append(100 * (value.value - low))
                highs.append(100 * (high - value.value))
            elif isinstance(value, Missing):
                gaps.append(x)
            ref = paper_value(paper, planner, gtype, label)
            if ref is not None:
                refs.append((x, ref))
        ax.bar(
            xs,
            heights,
            width,
            color=color,
            hatch=hatch,
            edgecolor="0.25",
            linewidth=0.4,
            label=_legend(planner, gtype),
            yerr=[lows, highs],
            error_kw={"elinewidth": 0.6, "capsize": 1.5, "ecolor": "0.35"},
        )
        for x in gaps:
            ax.text(x, 1.5, "n/a", rotation=90, ha="center", va="bottom", fontsize=5, color="0.4")
        if refs:
            ax.plot(
                [r[0] for r in refs],
                [r[1] for r in refs],
                linestyle="none",
                marker="_",
                markersize=max(3.0, 40 * width),
                color="black",
                markeredgewidth=1.2,
            )
    if any(key in paper for key in rows):
        ax.plot([], [], linestyle="none", marker="_", color="black", label="paper (real robot)")
    arrow = METRICS[metric].arrow
    ax.set_ylabel(f"{ylabel} {arrow}", fontsize=8)
    ax.set_ylim(0, 105)
    ax.set_xticks(range(len(labels)), labels, rotation=45, ha="right", fontsize=7)
    ax.tick_params(axis="y", labelsize=7)
    ax.spines[["top", "right"]].set_visible(False)
    ax.legend(
        fontsize=6,
        ncols=min(4, len(rows) + 1),
        frameon=False,
        loc="lower left",
        bbox_to_anchor=(0, 1.0),
    )
    ax.set_title(
        f"{report.protocol.name} v{report.protocol.version} ({report.protocol.hash()[:12]})",
        fontsize=7,
        loc="right",
    )
    return fig


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    """The figure encoded as ``png`` or ``svg`` (no timestamp metadata)."""
    buffer = io.BytesIO()
    metadata = {"Date": None} if fmt == "svg" else {"Software": None}
    with plt.rc_context({"svg.hashsalt": "grasp-type-bench"}):
        fig.savefig(buffer, format=fmt, dpi=150, metadata=metadata)
    return buffer.getvalue()


def write_plots(report: Report, out_dir: str | Path) -> dict[str, Path]:
    """Write ``<metric>.png`` and ``<metric>.svg`` for every metric of :data:`PLOT_METRICS`."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for metric in PLOT_METRICS:
        fig = plot_metric(report, metric)
        try:
            for fmt in ("png", "svg"):
                path = out / f"{metric}.{fmt}"
                path.write_bytes(figure_bytes(fig, fmt))
                paths[f"{metric}.{fmt}"] = path
        finally:
            plt.close(fig)
    return paths
