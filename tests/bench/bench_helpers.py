"""Shared helpers of the benchmark tests: a fixed protocol and a fixed synthetic record set."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from grasp_type_bench.bench.identity import PlannerIdentity
from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.records import TrialRecord
from grasp_type_bench.bench.runner import enumerate_tasks
from grasp_type_bench.bench.store import ResultStore
from grasp_type_bench.bench.synthetic import planner_identity, synthetic_trial

SYNTHETIC = "grasp_type_bench.bench.synthetic:synthetic_trial"

#: Ids like the objects stage's (YCB and built-in stand-ins) plus one object the paper lacks.
GOLDEN_IDS = (
    "073-a_lego_duplo",
    "006_mustard_bottle",
    "019_pitcher_base",
    "001_chips_can",
    "021_bleach_cleanser",
    "072-a_toy_airplane",
    "builtin/juice_box",
    "builtin/drano_max_gel",
    "builtin/mug",
)
GOLDEN_PROTOCOL = BenchmarkProtocol(
    name="golden",
    version=1,
    object_ids=GOLDEN_IDS,
    poses_per_object=2,
    base_seed=11,
    physics_protocol="v0",
)
GOLDEN_PLANNERS = ("type-aware", "heuristic", "my-planner", "type-free", "oracle")
GOLDEN_KWARGS = {
    "type-aware": {"lift_p": 0.9, "type_p": 0.95},
    "heuristic": {"lift_p": 0.4, "type_p": 0.7},
    "my-planner": {"lift_p": 0.6, "type_p": 0.5, "plan_fail_p": 0.2},
    "type-free": {"lift_p": 0.7, "type_p": 0.75},
    "oracle": {"privileged": True, "lift_p": 0.85},  # a ceiling row: not ranked
}


def golden_identities() -> dict[str, PlannerIdentity]:
    """The golden planners' identities, with a fixed package version (the tables show them)."""
    return {
        name: dataclasses.replace(
            planner_identity(name, GOLDEN_KWARGS[name]), package_version="golden"
        )
        for name in GOLDEN_PLANNERS
    }


def golden_dropped(task: dict) -> bool:
    """Trials left out of the golden set, to make gaps: one missing pose, and one object not run."""
    if task["planner"] != "my-planner":
        return False
    if task["object_id"] == "builtin/mug":
        return True
    return (
        task["requested_type"] == "power"
        and task["object_id"] == "019_pitcher_base"
        and task["pose_index"] == 1
    )


def write_golden_results(out_dir: Path) -> list[TrialRecord]:
    """Write the fixed synthetic record set into ``out_dir``; returns its records."""
    tasks = enumerate_tasks(
        GOLDEN_PROTOCOL, GOLDEN_PLANNERS, GOLDEN_IDS, GOLDEN_KWARGS, golden_identities()
    )
    with ResultStore.open(out_dir, GOLDEN_PROTOCOL, GOLDEN_IDS) as store:
        for task in tasks:
            if not golden_dropped(task):
                store.append(synthetic_trial(task))
        return store.records


def comparable(records: list[TrialRecord]) -> dict:
    """Records by key without measured durations: what must not depend on the backend."""
    return {r.key: r.comparable_dict() for r in records}
