"""A synthetic trial function: outcomes as a pure, deterministic function of the task's seeds.

It exercises the runner, the store, the backends and the reports without a simulator, and is
what their tests run. It draws uniform numbers from SHA-256 of the seeds (stable across numpy
versions and platforms), never from a global RNG. It is not a model of any planner: its numbers
mean nothing about grasping.

``planner_kwargs`` it reads (all optional):

* ``lift_p``: probability of a successful lift (default 0.7).
* ``type_p``: probability that a lift has the requested type (default 0.8).
* ``plan_fail_p``: probability of ``planning_failed`` (default 0.05).
* ``delay_s``: sleep per trial [s], to make runs interruptible in tests (default 0).
* ``privileged``: the planner sees the true outcome, like an oracle: it succeeds on every trial
  whose ``(object, pose, type)`` it is shown (``lift_p`` then applies to those cells, drawn
  without the planner's name), and its identity says ``privileged`` (default false).
* ``version``: the synthetic planner's version string (default :data:`SYNTHETIC_PLANNER_VERSION`),
  to exercise the planner-identity checks.

Its planners are not registered: :func:`planner_identity` (which the runner finds in this
module) gives their identity from the keyword arguments.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Mapping
from typing import Any

from grasp_type_bench.bench.identity import PlannerIdentity
from grasp_type_bench.bench.records import RECORD_SCHEMA_VERSION, collect_provenance

__all__ = ["SYNTHETIC_PLANNER_VERSION", "planner_identity", "synthetic_trial"]

SYNTHETIC_PLANNER_VERSION = "synthetic-1"
_NO_LIFT_REASONS = ("unreachable", "approach_collision", "no_contact", "lift_failed")
#: Simulated duration of one trial [s]: ~1850 steps of 2 ms (a full trial, docs/performance.md).
_SIM_TIME_S = 3.7


def planner_identity(name: str, kwargs: Mapping[str, Any]) -> PlannerIdentity:
    """The identity of synthetic planner ``name`` with ``kwargs`` (version from ``version``)."""
    from grasp_type_bench import __version__

    version = str(kwargs.get("version", SYNTHETIC_PLANNER_VERSION))
    return PlannerIdentity(
        name, version, str(__version__), None, dict(kwargs), bool(kwargs.get("privileged", False))
    )


def _uniform(task: Mapping[str, Any], tag: str, per_planner: bool = True) -> float:
    keys = ("pose_seed", "planner_seed", "planner", "requested_type")
    text = "/".join(str(task[k]) for k in keys if per_planner or k != "planner")
    digest = hashlib.sha256(f"{text}/{tag}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**64


def synthetic_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run one synthetic trial: task dict (see ``runner.make_task``) in, record dict out."""
    start = time.perf_counter()
    kwargs = dict(task.get("planner_kwargs") or {})
    if kwargs.get("delay_s"):
        time.sleep(float(kwargs["delay_s"]))
    requested = str(task["requested_type"])
    other = "power" if requested == "precision" else "precision"
    planned, executed, lift = requested, "none", False
    privileged = bool(kwargs.get("privileged", False))
    if privileged:  # an oracle: the cell decides, not the planner
        lift = _uniform(task, "cell", per_planner=False) < float(kwargs.get("lift_p", 0.7))
        executed = requested if lift else "none"
        reason = "none" if lift else "unreachable"
    elif _uniform(task, "plan") < float(kwargs.get("plan_fail_p", 0.05)):
        planned, reason = "none", "planning_failed"
    elif _uniform(task, "lift") < float(kwargs.get("lift_p", 0.7)):
        lift = True
        executed = requested if _uniform(task, "type") < float(kwargs.get("type_p", 0.8)) else other
        reason = "none" if executed == requested else "wrong_type"
    else:
        reason = _NO_LIFT_REASONS[int(_uniform(task, "reason") * len(_NO_LIFT_REASONS))]
    protocol = task["protocol"]
    identity = task.get("planner_identity") or planner_identity(task["planner"], kwargs).to_dict()
    return {
        "schema_version": RECORD_SCHEMA_VERSION,
        "protocol_name": protocol["name"],
        "protocol_hash": task["protocol_hash"],
        "planner": task["planner"],
        "planner_version": identity["version"],
        "planner_identity": dict(identity),
        "requested_type": requested,
        "object_id": task["object_id"],
        "pose_index": task["pose_index"],
        "trial_index": task["trial_index"],
        "pose_seed": task["pose_seed"],
        "planner_seed": task["planner_seed"],
        "planned_type": planned,
        "executed_type": executed,
        "lift_success": lift,
        "in_hand": lift,
        "type_match": executed == requested,
        "success": reason == "none",
        "failure_reason": reason,
        # Synthetic planner cost (deterministic, so golden tables stay fixed), not a measurement.
        "planning_time_s": round(0.05 + 0.1 * _uniform(task, "time"), 6),
        "sim_time_s": _SIM_TIME_S if planned != "none" else 0.0,
        "wall_time_s": time.perf_counter() - start,
        "score": round(_uniform(task, "score"), 6),
        "diagnostics": {"synthetic": True},
        "provenance": collect_provenance(str(protocol["physics_protocol"])),
    }
