"""Report tables built from a results directory: ranking, leaderboard, per-object, diagnostics.

Every number is recomputed from the trial records. The report opens with a one-sentence summary
and the ranking (:mod:`.ranking`: planners by success over all types, versions, ceiling rows,
success on the achievable trials, adjacent paired tests); the leaderboard gives one row per
planner and type in ranking order. The per-object tables follow the layout of the paper's two
figures (objects as columns, "All" last, one row per planner and type) with the paper's
real-robot row under each of ours; built-in models of paper objects are labelled as stand-ins.
Rendering to md/csv/json/latex is in :mod:`.formats`.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from grasp_type_bench.bench.metrics import (
    ALL,
    METRICS,
    CellMetrics,
    PairedComparison,
    Rate,
    cell_metrics,
    confusion_counts,
    paired_comparisons,
)
from grasp_type_bench.bench.paper_results import (
    PAPER_CORRECT_EXECUTION,
    PAPER_OBJECT_LABELS,
    PAPER_PLANNERS,
    PAPER_SUCCESS,
    object_labels,
    paper_label,
    paper_value,
)
from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.ranking import (
    ALPHA,
    RankedRow,
    Ranking,
    achievable_rate,
    build_ranking,
    summary_sentence,
)
from grasp_type_bench.bench.records import EXECUTED_TYPES, FAILURE_REASONS, TrialRecord
from grasp_type_bench.bench.store import ResultSet

__all__ = ["Column", "Report", "Table", "build_report", "order_planners"]

PAPER_SOURCE = "paper (real robot)"


@dataclass(frozen=True)
class Column:
    """A table column.

    Attributes:
        key: Field name in the rows (and the CSV/JSON key).
        label: Header text.
        fmt: How values render: ``text``, ``int``, ``n`` (done/expected), ``rate`` (percent),
            ``rate_ci`` (percent with Wilson 95 % CI), ``pct`` (a plain percent number),
            ``seconds``, ``pvalue`` or ``delta`` (signed percentage points).
        metric: Name in :data:`~.metrics.METRICS`; its direction arrow goes into the header.
    """

    key: str
    label: str
    fmt: str = "text"
    metric: str | None = None

    @property
    def header(self) -> str:
        """Label with the metric's direction arrow."""
        return f"{self.label} {METRICS[self.metric].arrow}" if self.metric else self.label


@dataclass(frozen=True)
class Table:
    """A named table: columns, rows (dicts by column key) and notes printed under it."""

    name: str
    title: str
    columns: tuple[Column, ...]
    rows: tuple[dict[str, Any], ...]
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Report:
    """Everything the report formats need."""

    protocol: BenchmarkProtocol
    object_ids: tuple[str, ...]
    labels: dict[str, str]
    planners: tuple[str, ...]
    cells: dict[tuple[str, str, str], CellMetrics]
    paired: tuple[PairedComparison, ...]
    tables: dict[str, Table] = field(default_factory=dict)
    ranking: Ranking | None = None
    summary: str = ""
    paper_reference: bool = True
    records: tuple[TrialRecord, ...] = ()

    def privileged(self, planner: str) -> bool:
        """Whether ``planner`` is a privileged ceiling row."""
        return self.ranking is not None and planner in self.ranking.privileged

    def columns(self) -> list[str]:
        """Object column labels in figure order, then ``"All"``."""
        return [*_ordered_labels(self.object_ids, self.labels), ALL]


def order_planners(planners: Sequence[str]) -> tuple[str, ...]:
    """The paper's planners in the paper's order, then the others alphabetically."""
    known = [p for p in PAPER_PLANNERS if p in planners]
    return (*known, *sorted(set(planners) - set(known)))


def _ordered_labels(object_ids: Sequence[str], labels: Mapping[str, str]) -> list[str]:
    ours = [labels[o] for o in object_ids]
    order = {lab: i for i, lab in enumerate(PAPER_OBJECT_LABELS)}
    known = sorted(
        (lab for lab in ours if paper_label(lab) in order), key=lambda x: order[paper_label(x)]
    )
    return known + [lab for lab in ours if paper_label(lab) not in order]


#: Named object sets beyond the paper's objects: no paper labels or paper numbers beside them.
_NON_PAPER_PREFIXES = ("ycb-all", "ycb-train", "builtin-train")


def _stand_ins(object_ids: Sequence[str]) -> set[str]:
    """Ids whose asset is a built-in model (the catalog says so, or a ``builtin/`` id)."""
    from grasp_type_bench.objects import get_entry
    from grasp_type_bench.objects.errors import UnknownObjectError

    out = set()
    for object_id in object_ids:
        try:
            builtin = get_entry(object_id).source == "builtin"
        except UnknownObjectError:
            builtin = object_id.startswith("builtin/")
        if builtin:
            out.add(object_id)
    return out


def build_report(results: ResultSet, label_overrides: Mapping[str, str] | None = None) -> Report:
    """Compute every metric and table of a results directory."""
    protocol = results.protocol
    object_ids = results.header.object_ids
    reference = not str(protocol.object_set or "").startswith(_NON_PAPER_PREFIXES)
    labels = object_labels(
        object_ids, label_overrides, stand_ins=_stand_ins(object_ids), patterns=reference
    )
    ranking = build_ranking(
        results.records, protocol, object_ids, sorted({r.planner for r in results.records})
    )
    planners = ranking.order
    grouped: dict[tuple[str, str, str], list[TrialRecord]] = defaultdict(list)
    for record in results.records:
        grouped[(record.planner, record.requested_type, labels[record.object_id])].append(record)
        grouped[(record.planner, record.requested_type, ALL)].append(record)
    per_object = protocol.trials_per_object()
    cells: dict[tuple[str, str, str], CellMetrics] = {}
    for planner in planners:
        for gtype in protocol.grasp_types:
            for obj in object_ids:
                key = (planner, gtype, labels[obj])
                cells[key] = cell_metrics(
                    grouped.get(key, []), planner, gtype, labels[obj], per_object
                )
            key = (planner, gtype, ALL)
            cells[key] = cell_metrics(
                grouped.get(key, []), planner, gtype, ALL, per_object * len(object_ids)
            )
    ranked = [p for p in planners if p not in ranking.privileged]
    paired = tuple(paired_comparisons(results.records, protocol, object_ids, ranked))
    report = Report(
        protocol,
        tuple(object_ids),
        labels,
        planners,
        cells,
        paired,
        ranking=ranking,
        summary=summary_sentence(ranking, protocol),
        paper_reference=reference,
        records=tuple(results.records),
    )
    for table in (
        _ranking(report),
        _leaderboard(report),
        _per_object(
            report, "success", "per_object_success", "Success rate [%] per object", PAPER_SUCCESS
        ),
        _per_object(
            report,
            "correct_execution",
            "per_object_correct_execution",
            "Correct-execution rate [%] per object",
            PAPER_CORRECT_EXECUTION,
        ),
        _per_object(report, "lift", "per_object_lift", "Lift-only rate [%] per object", {}),
        _confusion(report, results.records),
        _failures(report),
        _paired(report),
    ):
        report.tables[table.name] = table
    return report


def _protocol_note(report: Report) -> str:
    p = report.protocol
    return (
        f"protocol {p.name} v{p.version} (hash {p.hash()[:12]}): {len(report.object_ids)} objects "
        f"x {p.poses_per_object} poses x {p.trials_per_cell} trial(s) per planner and type"
    )


_GAP_NOTE = "— = missing cell (n done/required shown); never a partial average."


def _rank_text(row: RankedRow) -> str:
    if row.ceiling:
        return "ceiling"
    return "—" if row.rank is None else str(row.rank)


def _ranking(report: Report) -> Table:
    ranking = report.ranking
    assert ranking is not None
    types = report.protocol.grasp_types
    columns = [
        Column("rank", "rank"),
        Column("planner", "planner"),
        Column("version", "version (identity)"),
        Column("success", "success % [95% CI]", "rate_ci", "success"),
        *(Column(f"success_{t}", f"{t} %", "rate", "success") for t in types),
    ]
    if ranking.privileged:
        columns.append(Column("achievable", "on achievable %", "rate", "success"))
    columns += [
        Column("n", "n", "n"),
        Column("delta_next", "Δ to next [points]", "delta"),
        Column("p_next", "McNemar p vs next", "pvalue"),
    ]
    rows = []
    for row in ranking.rows:
        n_done = row.success.n if isinstance(row.success, Rate) else row.success.n_done
        cmp = row.vs_next
        rows.append(
            {
                "rank": _rank_text(row),
                "planner": row.planner,
                "version": row.version,
                "success": row.success,
                **{f"success_{t}": row.per_type[t] for t in types},
                "achievable": row.achievable,
                "n": (n_done, ranking.n_expected),
                "delta_next": None if cmp is None else 100 * cmp.difference,
                "p_next": None if cmp is None else cmp.p_value,
            }
        )
    notes = [
        _protocol_note(report),
        "Ranked by success over every requested type (ties: the higher Wilson 95 % lower bound "
        "first); an incomplete row is not ranked (—). Δ and the exact McNemar p compare each "
        f"row with the next on their paired trials (same type, object, pose, repeat); p < {ALPHA:g}"
        " marks a significant difference.",
    ]
    if ranking.privileged:
        notes.append(
            "ceiling = a privileged planner (it sees the true object state): not ranked. A trial "
            "(object, pose, type) is achievable when a privileged planner succeeded on it; "
            "'on achievable' = success on those trials only."
        )
    notes.append(_GAP_NOTE)
    return Table("ranking", "Ranking", tuple(columns), tuple(rows), tuple(notes))


def _leaderboard(report: Report) -> Table:
    ranking = report.ranking
    assert ranking is not None
    rank_of = {row.planner: _rank_text(row) for row in ranking.rows}
    columns = [
        Column("rank", "rank"),
        Column("planner", "planner"),
        Column("grasp_type", "type"),
        Column("success", "success % [95% CI]", "rate_ci", "success"),
    ]
    if ranking.privileged:
        columns.append(Column("achievable", "on achievable %", "rate", "success"))
    columns += [
        Column("lift", "lift %", "rate", "lift"),
        Column("correct_execution", "correct exec. %", "rate", "correct_execution"),
        Column("n", "n", "n"),
        Column("planning_time_s", "planning time [s]", "seconds", "planning_time"),
    ]
    if report.paper_reference:
        columns += [
            Column("paper_success", "paper success %", "pct"),
            Column("paper_correct_execution", "paper correct exec. %", "pct"),
        ]
    per_type = len(report.object_ids) * report.protocol.trials_per_object()
    rows = []
    for planner in report.planners:
        for gtype in report.protocol.grasp_types:
            cell = report.cells[(planner, gtype, ALL)]
            own = [r for r in report.records if r.planner == planner and r.requested_type == gtype]
            rows.append(
                {
                    "rank": rank_of[planner],
                    "planner": planner,
                    "grasp_type": gtype,
                    "success": cell.success,
                    "achievable": achievable_rate(own, ranking.achievable, per_type),
                    "lift": cell.lift,
                    "correct_execution": cell.correct_execution,
                    "n": (cell.n_done, cell.n_expected),
                    "planning_time_s": cell.planning_time_s,
                    "paper_success": paper_value(PAPER_SUCCESS, planner, gtype, ALL),
                    "paper_correct_execution": paper_value(
                        PAPER_CORRECT_EXECUTION, planner, gtype, ALL
                    ),
                }
            )
    notes = [
        _protocol_note(report),
        "success = successful lift with the requested type; correct exec. = lifts with the "
        "requested type / all lifts"
        + (
            "; paper = real robot, 40 trials per row (Lu & Hermans 2019)."
            if report.paper_reference
            else "."
        ),
        _GAP_NOTE,
    ]
    return Table(
        "leaderboard", "Leaderboard per grasp type", tuple(columns), tuple(rows), tuple(notes)
    )


def _per_object(
    report: Report,
    metric: str,
    name: str,
    title: str,
    paper: Mapping[tuple[str, str], Mapping[str, float]],
) -> Table:
    labels = report.columns()
    columns = (
        Column("planner", "planner"),
        Column("grasp_type", "type"),
        Column("source", "source"),
        *(Column(lab, lab, "rate") for lab in labels),
    )
    rows = []
    for planner in report.planners:
        for gtype in report.protocol.grasp_types:
            ours = {lab: getattr(report.cells[(planner, gtype, lab)], metric) for lab in labels}
            rows.append({"planner": planner, "grasp_type": gtype, "source": "ours", **ours})
            if report.paper_reference and (planner, gtype) in paper:
                refs = {lab: paper_value(paper, planner, gtype, lab) for lab in labels}
                rows.append(
                    {"planner": planner, "grasp_type": gtype, "source": PAPER_SOURCE, **refs}
                )
    full_title = f"{title} {METRICS[metric].arrow}"
    return Table(name, full_title, columns, tuple(rows), (_protocol_note(report), _GAP_NOTE))


def _confusion(report: Report, records: Sequence[TrialRecord]) -> Table:
    columns = (
        Column("planner", "planner"),
        Column("planned_type", "planned type"),
        *(Column(f"executed_{e}", f"executed {e}", "int") for e in EXECUTED_TYPES),
    )
    rows = []
    for planner in report.planners:
        counts = confusion_counts(r for r in records if r.planner == planner)
        for planned in EXECUTED_TYPES:
            row_counts = {f"executed_{e}": counts[(planned, e)] for e in EXECUTED_TYPES}
            if planned == "none" and not any(row_counts.values()):
                continue
            rows.append({"planner": planner, "planned_type": planned, **row_counts})
    note = (
        "Counts over all stored trials of each planner (every requested type); "
        "'none' = no plan / no grasp."
    )
    return Table("confusion", "Planned vs executed grasp type", columns, tuple(rows), (note,))


def _failures(report: Report) -> Table:
    columns = (
        Column("planner", "planner"),
        Column("grasp_type", "type"),
        Column("n", "n", "n"),
        *(Column(reason, reason, "int") for reason in FAILURE_REASONS),
    )
    rows = []
    for planner in report.planners:
        for gtype in report.protocol.grasp_types:
            cell = report.cells[(planner, gtype, ALL)]
            rows.append(
                {
                    "planner": planner,
                    "grasp_type": gtype,
                    "n": (cell.n_done, cell.n_expected),
                    **cell.failures,
                }
            )
    return Table("failures", "Failure reasons (counts)", columns, tuple(rows), ("none = success.",))


def _paired(report: Report) -> Table:
    columns = (
        Column("planner_a", "planner A"),
        Column("planner_b", "planner B"),
        Column("grasp_type", "type"),
        Column("pairs", "pairs", "n"),
        Column("both", "both succeed", "int"),
        Column("only_a", "only A", "int"),
        Column("only_b", "only B", "int"),
        Column("neither", "neither", "int"),
        Column("p_value", "McNemar p", "pvalue"),
    )
    rows = [
        {
            "planner_a": c.planner_a,
            "planner_b": c.planner_b,
            "grasp_type": c.grasp_type,
            "pairs": (c.n_pairs, c.n_expected),
            "both": c.both,
            "only_a": c.only_a,
            "only_b": c.only_b,
            "neither": c.neither,
            "p_value": c.p_value,
        }
        for c in report.paired
    ]
    note = (
        "Exact McNemar test (two-sided binomial test on the discordant pairs) on trials both "
        "planners ran with the same type, object, pose and repeat; pairs = matched/required."
    )
    return Table("paired", "Paired comparison of planners (success)", columns, tuple(rows), (note,))
