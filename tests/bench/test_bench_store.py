"""Result store: append, resume, refusal of another protocol, torn last line, corruption."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from grasp_type_bench.bench.errors import (
    PlannerChangedError,
    ProtocolMismatchError,
    ResultsNotFoundError,
    StoreCorruptError,
    StoreLockedError,
)
from grasp_type_bench.bench.protocol import canonical_json, get_protocol
from grasp_type_bench.bench.runner import enumerate_tasks
from grasp_type_bench.bench.store import RESULTS_FILE, SUPERSEDED_FILE, ResultStore, read_results
from grasp_type_bench.bench.synthetic import planner_identity, synthetic_trial

SMOKE = get_protocol("smoke")
IDS = SMOKE.object_ids or ()


def _records(planners: tuple[str, ...] = ("a", "b")) -> list[dict]:
    return [synthetic_trial(t) for t in enumerate_tasks(SMOKE, planners, IDS)]


def test_append_and_resume(tmp_path: Path) -> None:
    records = _records()
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        for data in records[:3]:
            store.append(data)
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        assert len(store.done_keys) == 3
        for data in records[3:]:
            store.append(data)
    loaded = read_results(tmp_path)
    assert [r.to_dict() for r in loaded.records] == records
    assert loaded.protocol == SMOKE and loaded.header.object_ids == IDS
    lines = (tmp_path / RESULTS_FILE).read_text().splitlines()
    assert len(lines) == 1 + len(records) and '"record_type":"header"' in lines[0]


def test_duplicate_append_refused(tmp_path: Path) -> None:
    data = _records()[0]
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        store.append(data)
        with pytest.raises(StoreCorruptError, match="already holds trial"):
            store.append(data)
    assert len(read_results(tmp_path).records) == 1


def test_other_protocol_refused(tmp_path: Path) -> None:
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        store.append(_records()[0])
    other = dataclasses.replace(SMOKE, base_seed=8)
    with pytest.raises(ProtocolMismatchError) as info:
        ResultStore.open(tmp_path, other, IDS)
    assert str(info.value) == (
        f"{tmp_path / RESULTS_FILE} holds results of protocol 'smoke' v{SMOKE.version} (hash "
        f"{SMOKE.hash()[:12]}); refusing to add results of protocol 'smoke' v{SMOKE.version} (hash "
        f"{other.hash()[:12]}). Results of different protocols are never merged: use another "
        "output directory"
    )
    with pytest.raises(ProtocolMismatchError, match="was created with objects"):
        ResultStore.open(tmp_path, SMOKE, ("builtin/box",))
    assert len(read_results(tmp_path).records) == 1


def test_record_of_another_protocol_refused(tmp_path: Path) -> None:
    data = _records()[0]
    data["protocol_hash"] = "0" * 64
    with ResultStore.open(tmp_path, SMOKE, IDS) as store, pytest.raises(ProtocolMismatchError):
        store.append(data)


def test_torn_last_line_is_ignored_then_truncated(tmp_path: Path) -> None:
    records = _records()
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        for data in records[:2]:
            store.append(data)
    path = tmp_path / RESULTS_FILE
    complete = path.read_bytes()
    with open(path, "ab") as fh:  # what a crash mid-write leaves: a prefix without newline
        fh.write(b'{"diagnostics":{"synthetic":true},"executed_ty')
    loaded = read_results(tmp_path)
    assert len(loaded.records) == 2 and loaded.torn_tail_bytes == 46
    assert path.read_bytes() != complete  # reading never modifies
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        assert store.recovered_torn_bytes == 46 and len(store.done_keys) == 2
        assert path.read_bytes() == complete
        store.append(records[2])
    assert [r.to_dict() for r in read_results(tmp_path).records] == records[:3]


def test_damage_in_the_middle_raises(tmp_path: Path) -> None:
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        for data in _records()[:2]:
            store.append(data)
    path = tmp_path / RESULTS_FILE
    lines = path.read_bytes().split(b"\n")
    lines[1] = lines[1][:20]
    path.write_bytes(b"\n".join(lines))
    with pytest.raises(StoreCorruptError, match="line 2 is not valid JSON"):
        read_results(tmp_path)
    with pytest.raises(StoreCorruptError, match="line 2 is not valid JSON"):
        ResultStore.open(tmp_path, SMOKE, IDS)


def test_not_a_results_file(tmp_path: Path) -> None:
    (tmp_path / RESULTS_FILE).write_text('{"hello": 1}\n')
    with pytest.raises(StoreCorruptError, match="is not a grasp-type-bench results file"):
        read_results(tmp_path)


def test_missing_results(tmp_path: Path) -> None:
    with pytest.raises(ResultsNotFoundError, match="no benchmark results in"):
        read_results(tmp_path / "nothing")


def test_second_writer_is_locked_out(tmp_path: Path) -> None:
    with (
        ResultStore.open(tmp_path, SMOKE, IDS),
        pytest.raises(StoreLockedError, match="is being written by another grasp-type-bench run"),
    ):
        ResultStore.open(tmp_path, SMOKE, IDS)
    ResultStore.open(tmp_path, SMOKE, IDS).close()


def _bumped(data: dict, **kwargs: object) -> dict:
    """``data`` as the synthetic planner with other keyword arguments would have written it."""
    identity = planner_identity(data["planner"], {**data["planner_identity"]["kwargs"], **kwargs})
    return {**data, "planner_version": identity.version, "planner_identity": identity.to_dict()}


def test_other_planner_identity_refused_on_append(tmp_path: Path) -> None:
    first, second = _records()[:2]
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        store.append(first)
        bumped = _bumped(second, version="synthetic-2")
        with pytest.raises(PlannerChangedError) as info:
            store.append(bumped)
    old, new = first["planner_identity"]["digest"], bumped["planner_identity"]["digest"]
    assert str(info.value) == (
        f"{tmp_path / RESULTS_FILE} holds results of planner 'a' identity {old}; refusing a "
        f"result of identity {new} (version 'synthetic-2'). Results of a changed planner are "
        "never merged with the old ones: use another output directory, or rerun_changed"
    )


def test_changed_identity_refused_on_open_then_superseded(tmp_path: Path) -> None:
    records = _records()
    with ResultStore.open(tmp_path, SMOKE, IDS) as store:
        for data in records:
            store.append(data)
    same = {"a": planner_identity("a", {}), "b": planner_identity("b", {})}
    with ResultStore.open(tmp_path, SMOKE, IDS, same) as store:  # unchanged: resumes
        assert len(store.done_keys) == len(records)
    changed = {**same, "b": planner_identity("b", {"lift_p": 0.2})}
    with pytest.raises(PlannerChangedError) as info:
        ResultStore.open(tmp_path, SMOKE, IDS, changed)
    text = str(info.value)
    assert f"{tmp_path / RESULTS_FILE} holds 4 trials of planner 'b' identity " in text
    assert 'kwargs {} -> {"lift_p":0.2}' in text
    assert "Write into another directory (--out), or run again with --rerun-changed" in text
    assert "'a'" not in text  # only the changed planner is named
    with ResultStore.open(tmp_path, SMOKE, IDS, changed, rerun_changed=True) as store:
        assert store.superseded == {"b": 4}
        assert {k[0] for k in store.done_keys} == {"a"}
    kept = read_results(tmp_path)
    assert [r.to_dict() for r in kept.records] == [r for r in records if r["planner"] == "a"]
    archive = (tmp_path / SUPERSEDED_FILE).read_text().splitlines()
    assert len(archive) == 1 + 4 and '"record_type":"header"' in archive[0]


def test_schema_1_results_are_read_but_not_extended(tmp_path: Path) -> None:
    records = _records(("a",))
    old = []
    for data in records:
        data = {k: v for k, v in data.items() if k != "planner_identity"}
        old.append({**data, "schema_version": 1})
    ResultStore.open(tmp_path, SMOKE, IDS).close()  # a header only
    with open(tmp_path / RESULTS_FILE, "a", encoding="utf-8") as fh:
        fh.writelines(canonical_json(r) + "\n" for r in old)
    assert [r.to_dict() for r in read_results(tmp_path).records] == old  # reports still work
    from grasp_type_bench.bench.tables import build_report

    ranking = build_report(read_results(tmp_path)).ranking
    assert ranking is not None and ranking.rows[0].version == "synthetic-1 (no identity)"
    with pytest.raises(PlannerChangedError) as info:
        ResultStore.open(tmp_path, SMOKE, IDS, {"a": planner_identity("a", {})})
    assert "holds 4 trials of planner 'a' without a recorded identity (schema-1 records" in str(
        info.value
    )


def test_a_header_from_an_older_version_says_so(tmp_path: Path) -> None:
    import hashlib
    import json

    ResultStore.open(tmp_path, SMOKE, IDS).close()
    path = tmp_path / RESULTS_FILE
    header = json.loads(path.read_text())
    del header["protocol"]["placement"]  # as written before the field existed, with its hash
    header["protocol_hash"] = hashlib.sha256(
        canonical_json(header["protocol"]).encode()
    ).hexdigest()
    path.write_text(canonical_json(header) + "\n")
    with pytest.raises(StoreCorruptError, match=r"it lacks the protocol fields \['placement'\]"):
        read_results(tmp_path)
