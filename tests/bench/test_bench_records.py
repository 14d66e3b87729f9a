"""Trial record schema: validation and its messages."""

from __future__ import annotations

import pytest

from grasp_type_bench.bench.errors import RecordSchemaError
from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.records import PROVENANCE_KEYS, TrialRecord, collect_provenance
from grasp_type_bench.bench.runner import make_task
from grasp_type_bench.bench.synthetic import synthetic_trial


def _record(**changes: object) -> dict:
    task = make_task(get_protocol("smoke"), "p", "precision", "builtin/mustard_bottle", 0, 0)
    data = synthetic_trial(task)
    data.update(changes)
    return data


def test_synthetic_record_is_valid_and_deterministic() -> None:
    a, b = TrialRecord.from_dict(_record()), TrialRecord.from_dict(_record())
    assert a.comparable_dict() == b.comparable_dict()
    assert a.key == ("p", "precision", "builtin/mustard_bottle", 0, 0)
    assert set(a.provenance) == {*PROVENANCE_KEYS, "blas"}  # blas: informative, not required
    assert a.provenance["blas"].startswith("openblas ")


def test_provenance_fields() -> None:
    prov = collect_provenance("phys", {"mesh": "abc"})
    assert prov["physics_protocol"] == "phys" and prov["asset_hashes"] == {"mesh": "abc"}
    assert prov["package_version"] and prov["numpy_version"] and prov["python_version"]


def test_unknown_and_missing_fields() -> None:
    data = _record(extra=1)
    del data["score"]
    with pytest.raises(RecordSchemaError) as info:
        TrialRecord.from_dict(data)
    assert str(info.value) == (
        "trial record fields do not match the schema: missing ['score'], unknown ['extra']"
    )


def test_schema_version_refused() -> None:
    with pytest.raises(RecordSchemaError) as info:
        TrialRecord.from_dict(_record(schema_version=3))
    assert str(info.value) == (
        "trial record schema_version 3 is not supported; this version of grasp-type-bench reads "
        "schema_version 1 and 2 (a newer version wrote it: upgrade grasp-type-bench)"
    )


def test_schema_1_records_are_read_without_an_identity() -> None:
    data = _record(schema_version=1)
    del data["planner_identity"]
    old = TrialRecord.from_dict(data)
    assert old.planner_identity is None and old.identity_digest is None
    assert old.to_dict() == data  # read as written: no identity invented
    with pytest.raises(RecordSchemaError, match=r"unknown \['planner_identity'\]"):
        TrialRecord.from_dict({**data, "planner_identity": {"digest": "x"}})


def test_record_identity_must_match_its_planner_and_digest() -> None:
    rec = TrialRecord.from_dict(_record())
    assert rec.planner_identity is not None
    assert rec.identity_digest == rec.planner_identity["digest"]
    assert rec.planner_identity["version"] == rec.planner_version == "synthetic-1"
    forged = {**rec.planner_identity, "kwargs": {"lift_p": 1.0}}
    with pytest.raises(RecordSchemaError, match="does not match its fields"):
        TrialRecord.from_dict(_record(planner_identity=forged))
    other = {**rec.planner_identity, "planner": "q"}
    other.pop("digest")
    with pytest.raises(RecordSchemaError, match="the record's planner 'p'"):
        TrialRecord.from_dict(_record(planner_identity=other))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (
            {"requested_type": "pinch"},
            "field 'requested_type': got 'pinch'; valid: precision, power",
        ),
        ({"failure_reason": "oops"}, "field 'failure_reason': got 'oops'"),
        ({"pose_index": -1}, "field 'pose_index': got -1; valid: an integer >= 0"),
        ({"lift_success": 1}, "field 'lift_success': got 1; valid: true or false"),
        ({"planning_time_s": float("nan")}, "field 'planning_time_s'"),
        ({"score": float("inf")}, "field 'score'"),
        ({"provenance": {}}, "field 'provenance'"),
    ],
)
def test_invalid_values(changes: dict, message: str) -> None:
    with pytest.raises(RecordSchemaError, match=message.replace("(", r"\(")):
        TrialRecord.from_dict(_record(**changes))


def test_consistency_of_outcome_flags() -> None:
    ok = _record(
        planned_type="precision",
        executed_type="precision",
        lift_success=True,
        in_hand=True,
        type_match=True,
        success=True,
        failure_reason="none",
    )
    TrialRecord.from_dict(ok)
    with pytest.raises(RecordSchemaError, match="'type_match'"):
        TrialRecord.from_dict({**ok, "executed_type": "power"})
    with pytest.raises(RecordSchemaError, match="'none' exactly when success is true"):
        TrialRecord.from_dict({**ok, "failure_reason": "wrong_type"})
    with pytest.raises(RecordSchemaError, match="false unless lift_success and type_match"):
        TrialRecord.from_dict({**ok, "lift_success": False})
