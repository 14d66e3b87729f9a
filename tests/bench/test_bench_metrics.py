"""Metrics: Wilson intervals, McNemar, cells with gaps, correct-execution definition."""

from __future__ import annotations

import math
from typing import Any

import pytest

from grasp_type_bench.bench.metrics import (
    Missing,
    Rate,
    cell_metrics,
    confusion_counts,
    mcnemar_exact,
    paired_comparisons,
    wilson_interval,
)
from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.records import TrialRecord
from grasp_type_bench.bench.runner import make_task
from grasp_type_bench.bench.synthetic import synthetic_trial
from grasp_type_bench.errors import ConfigError

PROTOCOL = BenchmarkProtocol(name="m", version=1, object_ids=("o",), poses_per_object=10)


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize(
    ("k", "n", "expected"),
    [
        (0, 40, (0.0, 0.08762)),
        (20, 40, (0.35199, 0.64801)),
        (40, 40, (0.91238, 1.0)),
        (33, 40, None),
    ],
)
def test_wilson_known_values(k: int, n: int, expected: tuple[float, float] | None) -> None:
    low, high = wilson_interval(k, n)
    ref = _wilson(k, n)
    assert low == pytest.approx(max(0.0, ref[0]), abs=1e-9) and high == pytest.approx(
        min(1.0, ref[1]), abs=1e-9
    )
    if expected is not None:
        assert (low, high) == pytest.approx(expected, abs=1e-5)


def test_wilson_rejects_impossible_counts() -> None:
    with pytest.raises(ConfigError, match="got 5/4"):
        wilson_interval(5, 4)


def test_mcnemar_exact_on_a_constructed_table() -> None:
    assert mcnemar_exact(1, 9) == pytest.approx(22 / 1024)  # 2 * P(X <= 1), X ~ Bin(10, 1/2)
    assert mcnemar_exact(9, 1) == pytest.approx(22 / 1024)
    assert mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(3, 3) == pytest.approx(1.0)


def _rec(pose: int, planner: str = "p", **outcome: Any) -> TrialRecord:
    data = synthetic_trial(make_task(PROTOCOL, planner, "precision", "o", pose, 0))
    data.update(outcome)
    return TrialRecord.from_dict(data)


OK: dict[str, Any] = {
    "planned_type": "precision",
    "executed_type": "precision",
    "lift_success": True,
    "in_hand": True,
    "type_match": True,
    "success": True,
    "failure_reason": "none",
}
WRONG = {
    **OK,
    "executed_type": "power",
    "type_match": False,
    "success": False,
    "failure_reason": "wrong_type",
}
DROP = {**OK, "executed_type": "none", "lift_success": False, "in_hand": False, "type_match": False,
        "success": False, "failure_reason": "lift_failed"}  # fmt: skip


def test_cell_metrics_rates() -> None:
    records = [_rec(i, **OK) for i in range(6)] + [_rec(6 + i, **WRONG) for i in range(2)]
    records += [_rec(8 + i, **DROP) for i in range(2)]
    cell = cell_metrics(records, "p", "precision", "o", 10)
    assert cell.success == Rate(6, 10) and cell.lift == Rate(8, 10)
    assert cell.correct_execution == Rate(6, 8)  # lifts with the requested type / all lifts
    assert cell.failures["wrong_type"] == 2 and cell.failures["lift_failed"] == 2
    assert cell.complete
    counts = confusion_counts(records)
    assert counts[("precision", "precision")] == 6 and counts[("precision", "power")] == 2
    assert counts[("precision", "none")] == 2 and counts[("power", "power")] == 0


def test_incomplete_cell_is_a_gap_not_a_partial_average() -> None:
    cell = cell_metrics([_rec(i, **OK) for i in range(7)], "p", "precision", "o", 10)
    assert cell.success == Missing(7, 10) and cell.planning_time_s == Missing(7, 10)
    assert not cell.complete


def test_no_lifts_leaves_correct_execution_undefined() -> None:
    cell = cell_metrics([_rec(i, **DROP) for i in range(10)], "p", "precision", "o", 10)
    assert cell.success == Rate(0, 10)
    assert cell.correct_execution == Missing(10, 10, "no lifts")


def test_paired_comparison_counts_discordant_pairs() -> None:
    a = [_rec(i, "a", **(OK if i < 8 else DROP)) for i in range(10)]
    b = [_rec(i, "b", **(OK if i in (0, 9) else DROP)) for i in range(10)]
    proto = BenchmarkProtocol(
        name="m", version=1, object_ids=("o",), poses_per_object=10, grasp_types=("precision",)
    )
    (cmp,) = paired_comparisons(a + b, proto, ("o",), ["a", "b"])
    assert (cmp.both, cmp.only_a, cmp.only_b, cmp.neither) == (1, 7, 1, 1)
    assert cmp.p_value == pytest.approx(mcnemar_exact(7, 1)) and cmp.complete
    (partial,) = paired_comparisons(a + b[:5], proto, ("o",), ["a", "b"])
    assert partial.n_pairs == 5 and not partial.complete
