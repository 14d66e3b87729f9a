"""The ranking of a results directory: order, ceiling rows, achievable trials, the summary sentence.

* Planners are ranked by success over every requested type (successful lifts with the requested
  type / trials, Wilson 95 % CI), ties broken by the interval's lower bound (the tighter of two
  equal rates ranks first), then by name; equal rate and bound share a rank. A planner whose row
  is incomplete is not ranked (a gap, never a partial average).
* A *privileged* planner (identity ``privileged``: it sees the true object state, e.g. the
  ``oracle``) is a ceiling, not an entry: its rows are marked and kept out of the ranking and of
  the comparisons.
* A trial cell ``(object_id, pose_index, requested_type)`` is *achievable* when a privileged
  planner's trial of that cell in the same results directory succeeded. With a complete
  privileged row, every planner's success on the achievable cells is shown beside its raw
  success: failures on cells that nobody can grasp say nothing about the planner.
* Adjacent ranked rows are compared with the exact McNemar test on their paired trials (same
  type, object, pose, repeat), pooled over the types.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from grasp_type_bench.bench.metrics import (
    Missing,
    PairedComparison,
    Rate,
    compare_pair,
)
from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.records import TrialRecord

__all__ = [
    "ALL_TYPES",
    "ALPHA",
    "Cell",
    "RankedRow",
    "Ranking",
    "achievable_cells",
    "achievable_rate",
    "build_ranking",
    "planner_version",
    "summary_sentence",
]

#: Significance level of the summary sentence.
ALPHA = 0.05
#: Label of comparisons pooled over every requested type.
ALL_TYPES = "all"

#: (object_id, pose_index, requested_type)
Cell = tuple[str, int, str]


@dataclass(frozen=True)
class RankedRow:
    """One planner in ranking order.

    Attributes:
        planner: Registry name.
        rank: 1-based rank; None for a ceiling row or an incomplete row.
        ceiling: The planner is privileged (a ceiling, not ranked).
        version: ``"<version> (<identity digest[:8]>)"``; schema-1 records: ``"<version> (no
            identity)"``.
        success: Success over every requested type (a gap while incomplete).
        per_type: Success per requested type.
        achievable: Success on the achievable cells (None when no privileged planner ran).
        vs_next: Paired comparison with the next ranked row (None for the last and unranked).
    """

    planner: str
    rank: int | None
    ceiling: bool
    version: str
    success: Rate | Missing
    per_type: Mapping[str, Rate | Missing]
    achievable: Rate | Missing | None
    vs_next: PairedComparison | None


@dataclass(frozen=True)
class Ranking:
    """The ranked rows (ranked, then unranked, then ceilings) and the run's achievable cells."""

    rows: tuple[RankedRow, ...]
    privileged: tuple[str, ...]
    achievable: frozenset[Cell] | Missing | None
    n_expected: int
    n_cells: int

    @property
    def order(self) -> tuple[str, ...]:
        """Planner names in row order."""
        return tuple(r.planner for r in self.rows)

    def ranked(self) -> list[RankedRow]:
        """The rows with a rank."""
        return [r for r in self.rows if r.rank is not None]


def planner_version(records: Iterable[TrialRecord]) -> str:
    """The version text of one planner's records (the store keeps one identity per planner)."""
    first = next(iter(records), None)
    if first is None:
        return "—"
    if first.planner_identity is None:
        return f"{first.planner_version} (no identity)"
    return f"{first.planner_version} ({str(first.planner_identity['digest'])[:8]})"


def _is_privileged(records: Sequence[TrialRecord]) -> bool:
    return any(bool((r.planner_identity or {}).get("privileged", False)) for r in records)


def _rate(records: Sequence[TrialRecord], n_expected: int) -> Rate | Missing:
    if len(records) != n_expected or not records:
        return Missing(len(records), n_expected)
    return Rate(sum(r.success for r in records), len(records))


def achievable_cells(
    records: Sequence[TrialRecord], privileged: Sequence[str], n_expected: int
) -> frozenset[Cell] | Missing | None:
    """Cells a privileged planner succeeded on; None without one; a gap while its row is partial.

    Args:
        records: Every record of the results directory.
        privileged: Names of the privileged planners.
        n_expected: Trials a complete row has (all types, objects, poses, repeats).
    """
    if not privileged:
        return None
    cells: set[Cell] = set()
    for name in privileged:
        own = [r for r in records if r.planner == name]
        if len(own) != n_expected:
            return Missing(len(own), n_expected, "oracle incomplete")
        cells.update((r.object_id, r.pose_index, r.requested_type) for r in own if r.success)
    return frozenset(cells)


def achievable_rate(
    records: Sequence[TrialRecord], cells: frozenset[Cell] | Missing | None, n_expected: int
) -> Rate | Missing | None:
    """Success of ``records`` (one planner's, possibly one type's) on the achievable cells."""
    if cells is None:
        return None
    if isinstance(cells, Missing):
        return cells
    if len(records) != n_expected:
        return Missing(len(records), n_expected)
    on = [r for r in records if (r.object_id, r.pose_index, r.requested_type) in cells]
    if not on:
        return Missing(0, 0, "no achievable trials")
    return Rate(sum(r.success for r in on), len(on))


def _sort_key(row: RankedRow) -> tuple[Any, ...]:
    rate = row.success
    assert isinstance(rate, Rate)
    return (-rate.value, -rate.ci[0], row.planner)


def build_ranking(
    records: Sequence[TrialRecord],
    protocol: BenchmarkProtocol,
    object_ids: Sequence[str],
    planners: Sequence[str],
) -> Ranking:
    """Rank ``planners`` on ``records`` (see the module docstring)."""
    per_type = len(object_ids) * protocol.trials_per_object()
    n_all = per_type * len(protocol.grasp_types)
    by_planner = {p: [r for r in records if r.planner == p] for p in planners}
    privileged = tuple(p for p in planners if _is_privileged(by_planner[p]))
    cells = achievable_cells(records, privileged, n_all)
    rows = []
    for p in planners:
        own = by_planner[p]
        rows.append(
            RankedRow(
                planner=p,
                rank=None,
                ceiling=p in privileged,
                version=planner_version(own),
                success=_rate(own, n_all),
                per_type={
                    t: _rate([r for r in own if r.requested_type == t], per_type)
                    for t in protocol.grasp_types
                },
                achievable=achievable_rate(own, cells, n_all),
                vs_next=None,
            )
        )
    ranked = sorted(
        (r for r in rows if not r.ceiling and isinstance(r.success, Rate)), key=_sort_key
    )
    unranked = sorted(
        (r for r in rows if not r.ceiling and r not in ranked), key=lambda r: r.planner
    )
    ceilings = [r for r in rows if r.ceiling]
    out: list[RankedRow] = []
    for i, row in enumerate(ranked):
        rank = i + 1
        if i and _sort_key(row)[:2] == _sort_key(ranked[i - 1])[:2]:
            rank = out[-1].rank or rank
        nxt = ranked[i + 1].planner if i + 1 < len(ranked) else None
        vs = (
            compare_pair(records, row.planner, nxt, protocol.grasp_types, n_all, ALL_TYPES)
            if nxt
            else None
        )
        out.append(_replace(row, rank=rank, vs_next=vs))
    n_cells = len(object_ids) * protocol.poses_per_object * len(protocol.grasp_types)
    return Ranking(tuple([*out, *unranked, *ceilings]), privileged, cells, n_all, n_cells)


def _replace(row: RankedRow, **changes: Any) -> RankedRow:
    import dataclasses

    return dataclasses.replace(row, **changes)


def _pct(rate: Rate) -> str:
    return f"{100 * rate.value:.1f} %"


def _ci(rate: Rate) -> str:
    low, high = rate.ci
    return f"[{100 * low:.1f}, {100 * high:.1f}]"


def summary_sentence(ranking: Ranking, protocol: BenchmarkProtocol) -> str:
    """One sentence: who leads, by how much, whether it is significant, and the ceiling."""
    ranked = ranking.ranked()
    name = protocol.name
    if not ranked:
        return (
            f"No planner has a complete row on {name} yet, so nothing is ranked "
            "(a missing trial is a gap, never averaged over)."
        )
    top = ranked[0]
    assert isinstance(top.success, Rate)
    lead = f"{top.planner} leads {name} with {_pct(top.success)} success {_ci(top.success)}"
    if len(ranked) == 1:
        text = (
            f"{top.planner} is the only ranked planner on {name}: {_pct(top.success)} success "
            f"{_ci(top.success)} over {top.success.n} trials"
        )
    else:
        second, cmp = ranked[1], top.vs_next
        assert isinstance(second.success, Rate) and cmp is not None
        gap = 100 * (top.success.value - second.success.value)
        verdict = "significant" if cmp.p_value < ALPHA else "not significant"
        if top.rank == second.rank:
            text = (
                f"{top.planner} and {second.planner} tie for the lead on {name} at "
                f"{_pct(top.success)} success {_ci(top.success)}"
            )
        else:
            text = f"{lead}, {gap:.1f} points above {second.planner} ({_pct(second.success)})"
        text += (
            f"; the difference is {verdict} at {ALPHA:g} (exact McNemar p = {cmp.p_value:.3g} on "
            f"{cmp.n_pairs} paired trials, {cmp.only_a} vs {cmp.only_b} discordant)"
        )
    ceiling = _ceiling_clause(ranking, top)
    return text + ceiling + "."


def _ceiling_clause(ranking: Ranking, top: RankedRow) -> str:
    cells = ranking.achievable
    if cells is None:
        return ""
    names = ", ".join(ranking.privileged)
    if isinstance(cells, Missing):
        return (
            f"; the privileged ceiling ({names}) is incomplete ({cells.n_done}/{cells.n_expected})"
        )
    share = len(cells) / ranking.n_cells
    clause = f"; {100 * share:.1f} % of the trials are achievable (privileged ceiling: {names})"
    if isinstance(top.achievable, Rate):
        clause += f", of which {top.planner} succeeds on {_pct(top.achievable)}"
    return clause
