"""The real trial function (GraspType-v0 + registered planners) through the runner."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.records import TrialRecord
from grasp_type_bench.bench.runner import make_task, run_benchmark
from grasp_type_bench.bench.trial import run_trial


def _records(path: Path) -> list[dict]:
    rows = [json.loads(line) for line in (path / "results.jsonl").read_text().splitlines() if line]
    recs = [TrialRecord.from_dict(r).comparable_dict() for r in rows if "planner" in r]
    return sorted(
        recs, key=lambda r: (r["planner"], r["requested_type"], r["object_id"], r["pose_index"])
    )


def test_serial_and_local_backends_give_identical_records(tmp_path: Path) -> None:
    protocol = get_protocol("smoke")
    run_benchmark(protocol, ["heuristic"], tmp_path / "serial", backend="serial")
    run_benchmark(protocol, ["heuristic"], tmp_path / "local", backend="local", workers=2)
    serial, local = _records(tmp_path / "serial"), _records(tmp_path / "local")
    assert len(serial) == 2 * 2 == len(local)  # 2 objects x 1 pose x 2 types
    for a, b in zip(serial, local, strict=True):
        a["provenance"].pop("git_revision"), b["provenance"].pop("git_revision")
        assert a == b


def test_trial_is_deterministic_and_records_validate() -> None:
    protocol = get_protocol("smoke")
    task = make_task(protocol, "heuristic", "power", protocol.object_ids[0], 0, 0)
    first, second = run_trial(task), run_trial(task)
    rec = TrialRecord.from_dict(first)
    assert rec.protocol_hash == protocol.hash()
    assert rec.planned_type in ("power", "none")
    assert TrialRecord.from_dict(second).comparable_dict() == rec.comparable_dict()
    assert rec.provenance["asset_hashes"][protocol.object_ids[0]]


def test_ray_backend_gives_the_serial_records(tmp_path: Path) -> None:
    ray = pytest.importorskip(
        "ray", reason="ray is not installed (pip install 'grasp-type-bench[ray]')"
    )
    protocol = get_protocol("smoke")
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    except Exception as exc:  # pragma: no cover - depends on the machine
        pytest.skip(f"a local Ray cluster could not start: {exc}")
    try:
        run_benchmark(protocol, ["heuristic"], tmp_path / "ray", backend="ray")
    finally:
        ray.shutdown()
    run_benchmark(protocol, ["heuristic"], tmp_path / "serial", backend="serial")
    serial, remote = _records(tmp_path / "serial"), _records(tmp_path / "ray")
    for a, b in zip(serial, remote, strict=True):
        a["provenance"].pop("git_revision"), b["provenance"].pop("git_revision")
        assert a == b


def test_a_plan_outside_the_action_space_is_the_planners_failed_trial() -> None:
    # Without its prior (an ablation) and in the paper's unbounded inference, MAP follows the
    # linear classifier out of the workspace; the env refuses the action, and the trial records
    # that instead of ending the run.
    protocol = get_protocol("smoke")
    task = make_task(
        protocol,
        "type-free",
        "precision",
        protocol.object_ids[0],
        0,
        0,
        {"prior_weight": 0.0, "mode": "paper"},
    )
    record = TrialRecord.from_dict(run_trial(task))
    assert record.failure_reason == "planning_failed" and not record.success
    assert "is outside the workspace" in record.diagnostics["error"]
    assert record.planned_type == "precision" and record.diagnostics["plan"]["theta"]


def test_protocol_observations_are_what_the_trials_planner_sees() -> None:
    import numpy as np

    from grasp_type_bench.bench import env_execution_protocol, protocol_observations
    from grasp_type_bench.errors import ConfigError
    from grasp_type_bench.grasp_types import GraspType
    from grasp_type_bench.planners import make_planner

    protocol = get_protocol("smoke")
    oid = protocol.object_ids[0]
    record = run_trial(make_task(protocol, "heuristic", "power", oid, 0, 0))
    [(got, k, obs)] = list(protocol_observations(protocol, [oid], [0]))
    assert (got, k) == (oid, 0) and {"depth", "intrinsics", "camera_pose"} <= set(obs)
    # the same planner, seed and settings plan the trial's action from it, to the bit
    planner = make_planner("heuristic")
    planner.bind_env(env_execution_protocol(protocol))
    planner.reset(seed=record["planner_seed"])
    plan = planner.plan(obs, GraspType.POWER)
    action = record["diagnostics"]["action"]
    assert plan.palm_pose.tolist() == action["palm_pose"]
    assert plan.preshape.tolist() == action["preshape"]
    # every pose of every object by default; a pose outside the protocol is refused
    assert [(o, p) for o, p, _ in protocol_observations("smoke")] == [
        (o, p) for o in protocol.object_ids for p in range(protocol.poses_per_object)
    ]
    again = dict(next(iter(protocol_observations(protocol, [oid], [0])))[2])
    np.testing.assert_array_equal(again["depth"], obs["depth"])
    with pytest.raises(ConfigError, match=r"pose index 5 is outside the poses 0\.\.0 of protocol"):
        list(protocol_observations(protocol, [oid], [5]))
