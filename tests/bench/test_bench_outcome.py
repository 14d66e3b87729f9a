"""One meaning of success in env and bench: the record's outcome is the env's verdict on the
action, whose type is the requested one (`bench/trial.py::outcome_fields`)."""

from __future__ import annotations

import pytest

from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.records import TrialRecord
from grasp_type_bench.bench.runner import make_task
from grasp_type_bench.bench.synthetic import synthetic_trial
from grasp_type_bench.bench.trial import outcome_fields
from grasp_type_bench.errors import GraspTypeBenchError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim.outcome import TrialOutcome


def _info(**fields) -> dict:
    outcome = TrialOutcome(
        **{
            "planned_type": "precision",
            "executed_type": "precision",
            "lift_success": True,
            "in_hand": True,
            "failure_reason": "none",
            "sim_time": 3.4,
            **fields,
        }
    )
    return outcome.to_info()


@pytest.mark.parametrize(
    ("fields", "expected"),
    [
        # a lift that slid more than 3 cm in the hand: lifted, not in hand, a success
        (
            {"in_hand": False},
            {"lift_success": True, "in_hand": False, "success": True, "failure_reason": "none"},
        ),
        # in the hand but not lifted (e.g. resting on the table): lift_failed
        (
            {"lift_success": False, "failure_reason": "lift_failed"},
            {"lift_success": False, "in_hand": True, "success": False},
        ),
        # lifted with the other type
        (
            {"executed_type": "power", "failure_reason": "wrong_type"},
            {"type_match": False, "success": False, "failure_reason": "wrong_type"},
        ),
        (
            {"executed_type": "none", "lift_success": False, "in_hand": False,
             "failure_reason": "no_contact"},
            {"executed_type": "none", "type_match": False, "failure_reason": "no_contact"},
        ),
    ],
)  # fmt: skip
def test_the_record_takes_the_envs_verdict(fields: dict, expected: dict) -> None:
    info = _info(**fields)
    out = outcome_fields(info, GraspType.PRECISION)
    for key, value in expected.items():
        assert out[key] == value, key
    for key in ("executed_type", "lift_success", "in_hand", "type_match", "success"):
        assert out[key] == info[key], key
    assert out["failure_reason"] == info["failure_reason"]
    assert out["sim_time_s"] == pytest.approx(3.4)
    assert out["type_match"] == (out["executed_type"] == "precision")  # against the request


def test_records_built_from_the_verdict_validate() -> None:
    task = make_task(get_protocol("smoke"), "p", "precision", "builtin/mustard_bottle", 0, 0)
    for fields in ({"in_hand": False}, {"executed_type": "power", "failure_reason": "wrong_type"}):
        record = synthetic_trial(task)
        record.update(
            planned_type="precision", **outcome_fields(_info(**fields), GraspType.PRECISION)
        )
        rec = TrialRecord.from_dict(record)
        assert rec.success == (fields == {"in_hand": False})


def test_a_verdict_on_another_type_than_requested_is_refused() -> None:
    info = _info(planned_type="power", executed_type="power")
    with pytest.raises(
        GraspTypeBenchError,
        match=r"the env judged a 'power' action, but 'precision' was requested",
    ):
        outcome_fields(info, GraspType.PRECISION)
