"""Charts a reader takes in at a glance: one colour per planner, one hatch per grasp type.

* ``success``: success over all objects per planner (ranking order; a privileged ceiling last, in
  grey), one bar per requested type; the paper's real-robot value as a white diamond on the bar
  it belongs to; the Wilson 95 % interval as a thin error bar only where a bar stands on at least
  :data:`MIN_N_FOR_CI` trials (below that the interval spans most of the axis and says only
  "too few trials": the tables give it).
* ``correct_execution``: the same for the correct-execution rate (n = the row's lifts, so the
  interval appears only for rows with enough lifts; a row without lifts has no bar, marked
  "no lifts").
* ``success_per_object``: success per object, only when every bar stands on at least
  :data:`MIN_N_PER_OBJECT` trials (``paper-large``: 25); with fewer (the paper's 5 per object)
  the per-object table carries the numbers and no chart is drawn. It has no error bars (the
  per-object table gives the intervals): at 25 trials they would fill the chart.

A gap (a cell with trials missing) gets no bar, only a "gap" mark: never a partial average. The
legend is built from explicit handles, so every entry shows the colour and hatch it stands for.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless; must precede pyplot
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from grasp_type_bench.bench.metrics import ALL, METRICS, Missing, Rate
from grasp_type_bench.bench.paper_results import (
    PAPER_CORRECT_EXECUTION,
    PAPER_SUCCESS,
    paper_value,
)
from grasp_type_bench.bench.tables import Report

__all__ = [
    "MIN_N_FOR_CI",
    "MIN_N_PER_OBJECT",
    "PLOT_METRICS",
    "chart_names",
    "figure_bytes",
    "planner_colors",
    "plot_metric",
    "plot_per_object",
    "write_plots",
]

#: Metrics that get an overall chart: name -> (y label, paper table).
PLOT_METRICS = {
    "success": ("Success rate (%)", PAPER_SUCCESS),
    "correct_execution": ("Correct execution rate (%)", PAPER_CORRECT_EXECUTION),
}
#: Fewest trials under a bar for its 95 % interval to be drawn (at n = 20 a 0 % bar's interval
#: reaches 16 %, at n = 5 it reaches 43 %).
MIN_N_FOR_CI = 20
#: Fewest trials per (planner, type, object) bar for the per-object chart to be drawn.
MIN_N_PER_OBJECT = 20

#: Fixed colours of the paper's planners (none black: black is the paper's marker edge).
_PAPER_COLORS = {"type-aware": "tab:red", "type-free": "tab:blue", "heuristic": "tab:orange"}
_OTHER_COLORS = ("tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
_CEILING_COLOR = "0.80"
#: Hatch of each requested type (the colour says the planner).
_TYPE_HATCHES = {"precision": "////", "power": ""}
_EXTRA_HATCHES = ("xx", "..", "--")


def planner_colors(report: Report) -> dict[str, str]:
    """One colour per planner: the paper's three fixed, others in ranking order, ceilings grey."""
    colors: dict[str, str] = {}
    others = iter(_OTHER_COLORS * (1 + len(report.planners) // len(_OTHER_COLORS)))
    for planner in report.planners:
        if report.privileged(planner):
            colors[planner] = _CEILING_COLOR
        else:
            colors[planner] = _PAPER_COLORS.get(planner) or next(others)
    return colors


def _hatches(types: Sequence[str]) -> dict[str, str]:
    extra = iter(_EXTRA_HATCHES)
    return {t: _TYPE_HATCHES[t] if t in _TYPE_HATCHES else next(extra, "") for t in types}


def _planner_label(report: Report, planner: str) -> str:
    return f"{planner}\n(ceiling)" if report.privileged(planner) else planner


def _bar(
    ax: Axes,
    x: float,
    width: float,
    value: Rate | Missing | None,
    color: str,
    hatch: str,
    paper: float | None,
    label: float = 0.0,
    ci: bool = True,
) -> None:
    """One bar with its optional thin CI, the paper's diamond, a gap mark and (``label``: the
    font size) its value, with its n when the interval is not drawn."""
    if isinstance(value, Rate):
        height = 100 * value.value
        low, high = value.ci
        ax.bar(x, height, width, color=color, hatch=hatch, edgecolor="0.2", linewidth=0.5)
        drawn = ci and value.n >= MIN_N_FOR_CI
        if label:  # the value, so a 0 % bar reads 0, not missing; at the foot of a tall bar
            # one decimal, as in the tables (":.0f" rounds 42.5 to 42 and 67.5 to 68)
            text = f"{height:.1f}" if drawn else f"{height:.1f}\nn={value.n}"
            y = 1.0 if height >= 15 else (100 * high if drawn else height) + 1.5
            ax.text(x, y, text, ha="center", va="bottom", fontsize=label, color="0.1",
                    linespacing=0.9, bbox={"boxstyle": "square,pad=0.1", "facecolor": "white",
                                           "alpha": 0.75, "linewidth": 0})  # fmt: skip
        if drawn:
            ax.errorbar(
                x,
                height,
                yerr=[[height - 100 * low], [100 * high - height]],
                fmt="none",
                ecolor="0.15",
                elinewidth=0.7,
                capsize=2.0,
            )
    elif isinstance(value, Missing):
        text = "no lifts" if value.reason == "no lifts" else "gap"
        ax.text(x, 1.5, text, rotation=90, ha="center", va="bottom", fontsize=6, color="0.35")
    if paper is not None:
        ax.plot(
            x, paper, linestyle="none", marker="D", markersize=5, markerfacecolor="white",
            markeredgecolor="black", markeredgewidth=1.0, zorder=5,
        )  # fmt: skip


def _paper_handle() -> Line2D:
    return Line2D([], [], linestyle="none", marker="D", markersize=5, markerfacecolor="white",
                  markeredgecolor="black", label="paper (real robot)")  # fmt: skip


def _legend(ax: Axes, report: Report, types: Sequence[str], paper: bool, ci: bool) -> None:
    """The legend above the bars, in as many columns as the axes hold."""
    hatches = _hatches(types)
    handles: list[Patch | Line2D] = [
        Patch(facecolor="white", edgecolor="0.2", hatch=hatches[t], label=f"{t} (requested)")
        for t in types
    ]
    if paper:
        handles.append(_paper_handle())
    if ci:
        handles.append(
            Line2D([], [], color="0.15", linewidth=0.7, label=f"95 % CI (n ≥ {MIN_N_FOR_CI})")
        )
    _outside_legend(ax, handles, ncols=len(handles) if len(report.planners) >= 4 else 2)


def _outside_legend(ax: Axes, handles: Sequence[Patch | Line2D], ncols: int) -> None:
    """A legend above the axes (outside them: it never hides a bar or a diamond)."""
    fig = ax.get_figure()
    assert isinstance(fig, Figure)
    fig.legend(handles=list(handles), fontsize=7, frameon=False, loc="outside upper right",
               ncols=ncols)  # fmt: skip


def _style(ax: Axes, metric: str, ylabel: str, report: Report, title: str) -> None:
    ax.set_ylabel(f"{ylabel} {METRICS[metric].arrow}", fontsize=8)
    ax.set_ylim(0, 105)
    ax.set_yticks(range(0, 101, 20))
    ax.tick_params(axis="y", labelsize=7)
    ax.spines[["top", "right"]].set_visible(False)
    ax.grid(axis="y", color="0.92", linewidth=0.6)
    ax.set_axisbelow(True)
    p = report.protocol
    ax.set_title(f"{title} — {p.name} v{p.version} ({p.hash()[:12]})", fontsize=8, loc="left")


def plot_metric(report: Report, metric: str) -> Figure:
    """The overall chart of ``metric`` (a key of :data:`PLOT_METRICS`): planners × types."""
    ylabel, paper_table = PLOT_METRICS[metric]
    types = report.protocol.grasp_types
    colors, hatches = planner_colors(report), _hatches(types)
    planners = report.planners
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(planners) + 1.5), 3.4), layout="constrained")
    width = 0.8 / max(1, len(types))
    any_paper = any_ci = False
    for i, planner in enumerate(planners):
        for j, gtype in enumerate(types):
            x = i - 0.4 + width * (j + 0.5)
            value = getattr(report.cells[(planner, gtype, ALL)], metric)
            ref = paper_value(paper_table, planner, gtype, ALL) if report.paper_reference else None
            _bar(ax, x, width * 0.92, value, colors[planner], hatches[gtype], ref, label=6.5)
            any_paper |= ref is not None
            any_ci |= isinstance(value, Rate) and value.n >= MIN_N_FOR_CI
    ax.set_xticks(range(len(planners)), [_planner_label(report, p) for p in planners], fontsize=8)
    for tick, planner in zip(ax.get_xticklabels(), planners, strict=True):
        tick.set_color("0.35" if report.privileged(planner) else colors[planner])
    _style(ax, metric, ylabel, report, f"{METRICS[metric].label.capitalize()}, all objects")
    _legend(ax, report, types, any_paper, any_ci)
    return fig


def _min_n_per_object(report: Report) -> int:
    return report.protocol.trials_per_object()


def plot_per_object(report: Report) -> Figure | None:
    """Success per object and planner × type, or None when a bar would have too few trials."""
    if _min_n_per_object(report) < MIN_N_PER_OBJECT:
        return None
    labels = [lab for lab in report.columns() if lab != ALL]
    types = report.protocol.grasp_types
    colors, hatches = planner_colors(report), _hatches(types)
    rows = [(p, t) for p in report.planners for t in types]
    fig, ax = plt.subplots(
        figsize=(min(14.0, max(6.0, 0.2 * len(rows) * len(labels) + 1.5)), 3.8),
        layout="constrained",
    )
    width = 0.84 / max(1, len(rows))
    any_paper = False
    for i, (planner, gtype) in enumerate(rows):
        for j, label in enumerate(labels):
            x = j - 0.42 + width * (i + 0.5)
            value = report.cells[(planner, gtype, label)].success
            ref = (
                paper_value(PAPER_SUCCESS, planner, gtype, label)
                if report.paper_reference
                else None
            )
            _bar(ax, x, width * 0.92, value, colors[planner], hatches[gtype], ref, ci=False)
            any_paper |= ref is not None
    ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=7)
    _style(ax, "success", "Success rate (%)", report, "Success per object")
    handles: list[Patch | Line2D] = [
        Patch(facecolor=colors[p], edgecolor="0.2", label=p) for p in report.planners
    ]
    handles += [Patch(facecolor="white", edgecolor="0.2", hatch=hatches[t], label=t) for t in types]
    if any_paper:
        handles.append(_paper_handle())
    _outside_legend(ax, handles, ncols=len(handles))
    return fig


def chart_names(report: Report) -> list[str]:
    """The charts :func:`write_plots` draws for ``report``, in page order."""
    names = list(PLOT_METRICS)
    if _min_n_per_object(report) >= MIN_N_PER_OBJECT:
        names.append("success_per_object")
    return names


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    """The figure encoded as ``png`` or ``svg`` (no timestamp metadata)."""
    buffer = io.BytesIO()
    metadata = {"Date": None} if fmt == "svg" else {"Software": None}
    with plt.rc_context({"svg.hashsalt": "grasp-type-bench"}):
        fig.savefig(buffer, format=fmt, dpi=150, metadata=metadata)
    return buffer.getvalue()


def write_plots(report: Report, out_dir: str | Path) -> dict[str, Path]:
    """Write ``<chart>.png`` and ``<chart>.svg`` for every chart of :func:`chart_names`."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for name in chart_names(report):
        fig = plot_per_object(report) if name == "success_per_object" else plot_metric(report, name)
        assert fig is not None
        try:
            for fmt in ("png", "svg"):
                path = out / f"{name}.{fmt}"
                path.write_bytes(figure_bytes(fig, fmt))
                paths[f"{name}.{fmt}"] = path
        finally:
            plt.close(fig)
    return paths
