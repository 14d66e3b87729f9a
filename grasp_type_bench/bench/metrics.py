"""Benchmark metrics, computed from trial records (never from stored averages).

Per (planner, requested type) and per object or ``"All"`` (docs/method.md §5 and §7):

* success rate: successful lifts with the requested type / trials, Wilson 95 % CI;
* lift-only rate: successful lifts / trials;
* correct-execution rate: successful lifts with the requested type / successful lifts
  (undefined without lifts);
* mean planning time [s], failure reason counts, planned-vs-executed type confusion.

A cell with fewer trials than the protocol requires is :class:`Missing` (with the number done):
a gap, never a partial average. Paired comparisons between planners on the same trials use the
exact McNemar test (two-sided binomial test on the discordant pairs).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import combinations

from scipy.stats import binomtest

from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.records import EXECUTED_TYPES, FAILURE_REASONS, TrialRecord
from grasp_type_bench.errors import ConfigError

__all__ = [
    "ALL",
    "METRICS",
    "CellMetrics",
    "MetricDef",
    "Missing",
    "PairedComparison",
    "Rate",
    "cell_metrics",
    "compare_pair",
    "confusion_counts",
    "mcnemar_exact",
    "paired_comparisons",
    "wilson_interval",
]

#: Column name of the pooled cell over all objects.
ALL = "All"


@dataclass(frozen=True)
class MetricDef:
    """A metric's definition: its name, table label, unit and direction."""

    name: str
    label: str
    higher_is_better: bool
    unit: str = "%"

    @property
    def arrow(self) -> str:
        """↑ when higher is better, ↓ otherwise."""
        return "↑" if self.higher_is_better else "↓"


#: The metrics of the leaderboard, by name.
METRICS: dict[str, MetricDef] = {
    m.name: m
    for m in (
        MetricDef("success", "success", True),
        MetricDef("lift", "lift", True),
        MetricDef("correct_execution", "correct execution", True),
        MetricDef("planning_time", "planning time", False, unit="s"),
    )
}


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``scipy.stats.binomtest``).

    Returns:
        (low, high) as fractions in [0, 1].
    """
    if trials < 1 or not 0 <= successes <= trials:
        raise ConfigError(
            f"Wilson interval needs 0 <= successes <= trials, trials >= 1; got {successes}/{trials}"
        )
    ci = binomtest(successes, trials).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


@dataclass(frozen=True)
class Rate:
    """``k`` of ``n`` trials, with its Wilson 95 % CI."""

    k: int
    n: int

    @property
    def value(self) -> float:
        """k / n."""
        return self.k / self.n

    @property
    def ci(self) -> tuple[float, float]:
        """Wilson 95 % interval as fractions."""
        return wilson_interval(self.k, self.n)


@dataclass(frozen=True)
class Missing:
    """A gap: the cell lacks trials (``n_done`` of ``n_expected``) or is undefined (no lifts)."""

    n_done: int
    n_expected: int
    reason: str = "incomplete"


@dataclass(frozen=True)
class CellMetrics:
    """Metrics of one (planner, requested type, object or ``"All"``) cell."""

    planner: str
    grasp_type: str
    object: str
    n_done: int
    n_expected: int
    success: Rate | Missing
    lift: Rate | Missing
    correct_execution: Rate | Missing
    planning_time_s: float | Missing
    failures: dict[str, int]

    @property
    def complete(self) -> bool:
        """Every required trial is present."""
        return self.n_done == self.n_expected


def cell_metrics(
    records: Sequence[TrialRecord], planner: str, grasp_type: str, obj: str, n_expected: int
) -> CellMetrics:
    """Metrics of the given records, which must all belong to one cell."""
    n = len(records)
    failures = Counter(r.failure_reason for r in records)
    failure_counts = {reason: failures.get(reason, 0) for reason in FAILURE_REASONS}
    if n != n_expected or n == 0:
        gap = Missing(n, n_expected)
        return CellMetrics(
            planner, grasp_type, obj, n, n_expected, gap, gap, gap, gap, failure_counts
        )
    lifts = [r for r in records if r.lift_success]
    correct: Rate | Missing = (
        Rate(sum(r.type_match for r in lifts), len(lifts)) if lifts else Missing(n, n, "no lifts")
    )
    return CellMetrics(
        planner=planner,
        grasp_type=grasp_type,
        object=obj,
        n_done=n,
        n_expected=n_expected,
        success=Rate(sum(r.success for r in records), n),
        lift=Rate(len(lifts), n),
        correct_execution=correct,
        planning_time_s=sum(r.planning_time_s for r in records) / n,
        failures=failure_counts,
    )


def confusion_counts(records: Iterable[TrialRecord]) -> dict[tuple[str, str], int]:
    """Counts of (planned_type, executed_type) over ``records``, every pair present."""
    counts = Counter((r.planned_type, r.executed_type) for r in records)
    return {(p, e): counts.get((p, e), 0) for p in EXECUTED_TYPES for e in EXECUTED_TYPES}


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value from the discordant pair counts (1.0 when none)."""
    if only_a < 0 or only_b < 0:
        raise ConfigError(f"discordant counts must be >= 0, got {only_a}, {only_b}")
    if only_a + only_b == 0:
        return 1.0
    return float(binomtest(only_a, only_a + only_b, 0.5).pvalue)


@dataclass(frozen=True)
class PairedComparison:
    """Planner A vs B on the trials both ran with the same (type, object, pose, repeat).

    Attributes:
        both, only_a, only_b, neither: Pair counts by success of A and B.
        n_expected: Pairs the protocol requires; fewer means an incomplete comparison.
        p_value: Exact McNemar p-value (two-sided).
    """

    planner_a: str
    planner_b: str
    grasp_type: str
    both: int
    only_a: int
    only_b: int
    neither: int
    n_expected: int
    p_value: float

    @property
    def n_pairs(self) -> int:
        """Matched pairs."""
        return self.both + self.only_a + self.only_b + self.neither

    @property
    def complete(self) -> bool:
        """Every required pair is present."""
        return self.n_pairs == self.n_expected

    @property
    def difference(self) -> float:
        """Success of A minus success of B on the matched pairs (a fraction; 0 without pairs)."""
        return (self.only_a - self.only_b) / self.n_pairs if self.n_pairs else 0.0


def compare_pair(
    records: Sequence[TrialRecord],
    planner_a: str,
    planner_b: str,
    grasp_types: Sequence[str],
    n_expected: int,
    label: str,
) -> PairedComparison:
    """Exact McNemar comparison of two planners on their matched trials of ``grasp_types``.

    A pair is the two planners' trials of the same (type, object, pose, repeat); ``label`` names
    the comparison's type column (a type, or ``"all"`` when several types are pooled).
    """
    wanted = set(grasp_types)
    success = {r.key: r.success for r in records if r.requested_type in wanted}
    counts: Counter[tuple[bool, bool]] = Counter()
    for (planner, rtype, obj, pose, trial), ok in success.items():
        if planner != planner_a:
            continue
        other = success.get((planner_b, rtype, obj, pose, trial))
        if other is not None:
            counts[(ok, other)] += 1
    return PairedComparison(
        planner_a=planner_a,
        planner_b=planner_b,
        grasp_type=label,
        both=counts[(True, True)],
        only_a=counts[(True, False)],
        only_b=counts[(False, True)],
        neither=counts[(False, False)],
        n_expected=n_expected,
        p_value=mcnemar_exact(counts[(True, False)], counts[(False, True)]),
    )


def paired_comparisons(
    records: Sequence[TrialRecord],
    protocol: BenchmarkProtocol,
    object_ids: Sequence[str],
    planners: Sequence[str],
) -> list[PairedComparison]:
    """Exact McNemar comparisons of every planner pair, per grasp type (in protocol order)."""
    per_type = len(object_ids) * protocol.trials_per_object()
    return [
        compare_pair(records, a, b, (gtype,), per_type, gtype)
        for gtype in protocol.grasp_types
        for a, b in combinations(planners, 2)
    ]
