"""The `smoke-lift` protocol: real benchmark trials that reach the close, the lift and the
judgment, with their outcomes pinned (the feasible heuristic and the privileged oracle; the
learned planners' outcomes follow their bundled models and are not pinned here)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.records import TrialRecord
from grasp_type_bench.bench.runner import run_benchmark
from grasp_type_bench.sim.trial_config import TrialConfig

MUSTARD, LEGO, PLANE = "builtin/mustard_bottle", "builtin/lego_duplo", "builtin/toy_airplane"

#: (planner, requested type, object) -> (failure_reason, executed_type, lift_success, in_hand)
PINNED = {
    ("heuristic", "power", MUSTARD): ("none", "power", True, True),
    ("heuristic", "precision", MUSTARD): ("lift_failed", "none", False, False),
    ("heuristic", "power", LEGO): ("no_contact", "none", False, False),
    ("heuristic", "precision", LEGO): ("no_contact", "none", False, False),
    ("heuristic", "power", PLANE): ("no_feasible_plan", "none", False, False),
    ("heuristic", "precision", PLANE): ("no_feasible_plan", "none", False, False),
    ("oracle", "power", MUSTARD): ("none", "power", True, True),
    ("oracle", "precision", MUSTARD): ("none", "precision", True, True),
    ("oracle", "power", LEGO): ("no_contact", "none", False, False),
    ("oracle", "precision", LEGO): ("none", "precision", True, True),
    ("oracle", "power", PLANE): ("none", "power", True, True),
    # lifted with a fingertip pinch, but it slid more than 3 cm in the hand: still a success
    ("oracle", "precision", PLANE): ("none", "precision", True, False),
}


_CFG = TrialConfig()
#: Simulated time of a trial that ran the whole approach, the stiffening, the lift and the hold
#: (the close itself takes some more) [s].
_AFTER_APPROACH_TO_JUDGMENT = (
    _CFG.approach_time + _CFG.stiffen_time + _CFG.lift_time + 2 * _CFG.settle_time + _CFG.hold_time
)


@pytest.fixture(scope="module")
def records(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str, str], TrialRecord]:
    out: Path = tmp_path_factory.mktemp("smoke-lift")
    run_benchmark(get_protocol("smoke-lift"), ["heuristic", "oracle"], out, backend="serial")
    rows = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines() if x]
    recs = [TrialRecord.from_dict(r) for r in rows if "planner" in r]
    return {(r.planner, r.requested_type, r.object_id): r for r in recs}


def test_the_protocol_is_three_built_in_objects_one_pose() -> None:
    protocol = get_protocol("smoke-lift")
    assert protocol.object_ids == (MUSTARD, LEGO, PLANE) and protocol.poses_per_object == 1
    assert protocol.env_id == "GraspType-v0" and protocol.grasp_types == ("precision", "power")


def test_pinned_outcomes(records) -> None:
    assert set(records) == set(PINNED)
    got = {
        key: (r.failure_reason, r.executed_type, r.lift_success, r.in_hand)
        for key, r in records.items()
    }
    assert got == PINNED
    for key, r in records.items():
        # one meaning of success: a lift with the requested type, whatever the slip
        assert r.success == (r.lift_success and r.executed_type == r.requested_type), key
        assert r.type_match == (r.executed_type == r.requested_type), key
        assert r.planned_type in (r.requested_type, "none"), key


def test_executed_trials_report_their_rise_and_reach_the_judgment(records) -> None:
    for key, r in records.items():
        if r.failure_reason == "no_feasible_plan":
            assert "trial" not in r.diagnostics and r.diagnostics["verdicts"], key
            continue
        trial = r.diagnostics["trial"]
        assert trial["steps"] > 0 and r.sim_time_s > 0.0, key
        if r.failure_reason in ("none", "lift_failed", "wrong_type"):  # lifted and judged
            assert r.sim_time_s > _AFTER_APPROACH_TO_JUDGMENT, key
        if r.lift_success:
            assert trial["object_rise"] >= 0.05 and r.diagnostics["trial"]["contacts"], key
        else:
            assert trial["object_rise"] < 0.05, key
