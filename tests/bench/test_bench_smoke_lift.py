"""The `smoke-lift` protocol: real benchmark trials that reach the close, the lift and the
judgment, with their outcomes pinned: the feasible heuristic and the privileged oracle (lifts,
slips, ``lift_failed``, ``no_contact``, ``no_feasible_plan``), and a test planner whose plans
fail in every remaining way (``unreachable``, ``pregrasp_collision``, ``approach_collision``,
``wrong_type``, ``planning_failed``, ``segmentation_failed``). ``sim_unstable`` has no plan that
produces it (the executor's own tests construct it: ``tests/sim/test_judgment.py``). The learned
planners' outcomes follow their bundled models and are not pinned here."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.records import TrialRecord
from grasp_type_bench.bench.runner import run_benchmark
from grasp_type_bench.errors import SegmentationError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners.base import GraspPlan
from grasp_type_bench.planners.errors import PlannerInputError
from grasp_type_bench.sim.constants import TABLE_TOP_Z
from grasp_type_bench.sim.scripted import SCRIPTED_PRESHAPE, palm_quat, side_grasp_pose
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
    ("oracle", "power", LEGO): ("none", "power", True, True),  # k = 48 since oracle 1.1.0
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


class FailurePlanner:
    """A privileged test planner whose plans fail each in their own way on `smoke-lift`: the
    failure reasons the feasible planners never produce, through the bench's whole path."""

    name = "smoke-failures"
    version = "1.0"
    privileged = True
    supported_types = (GraspType.PRECISION, GraspType.POWER)

    def reset(self, seed: int | None = None) -> None:
        pass

    def plan(self, observation: Any, grasp_type: Any = None, *, privileged: Any) -> GraspPlan:
        verts = np.asarray(privileged.asset.vertices) @ privileged.object_pose[:3, :3].T
        verts += privileged.object_pose[:3, 3]
        lo, hi = verts.min(axis=0), verts.max(axis=0)
        centre, radius = 0.5 * (lo + hi), 0.5 * float(hi[0] - lo[0])
        side = palm_quat(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
        kind = (privileged.object_id, GraspType(grasp_type).label)
        if kind == (MUSTARD, "power"):  # ends 3 cm inside the bottle
            pose, preshape = side_grasp_pose(centre, radius, -0.03)
        elif kind == (MUSTARD, "precision"):  # the pinch with the palm on the bottle: a wrap
            pose, preshape = side_grasp_pose(centre, radius, 0.0)
        elif kind == (LEGO, "power"):  # beyond the arm's reach
            pose, preshape = np.concatenate([[1.4, 0.0, 1.2], side]), SCRIPTED_PRESHAPE
        elif kind == (LEGO, "precision"):  # the pre-grasp in the table
            pose = np.concatenate([[centre[0] - 0.15, centre[1], TABLE_TOP_Z + 0.03], side])
            preshape = SCRIPTED_PRESHAPE
        elif kind == (PLANE, "precision"):  # what perception raises when it finds no object
            raise SegmentationError(f"smoke-failures segments nothing for {kind}")
        else:
            raise PlannerInputError(f"smoke-failures plans nothing for {kind}")
        return GraspPlan(grasp_type=grasp_type, palm_pose=pose, preshape=preshape)


#: (requested type, object) -> (failure_reason, executed_type, lift_success) of FailurePlanner
FAILURES = {
    ("power", MUSTARD): ("approach_collision", "none", False),
    ("precision", MUSTARD): ("wrong_type", "power", True),
    ("power", LEGO): ("unreachable", "none", False),
    ("precision", LEGO): ("pregrasp_collision", "none", False),
    ("power", PLANE): ("planning_failed", "none", False),
    ("precision", PLANE): ("segmentation_failed", "none", False),
}


def test_every_failure_kind_through_the_bench(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from grasp_type_bench.bench import trial
    from grasp_type_bench.planners import available_planners, registry

    available_planners()  # the built-ins and entry points first
    monkeypatch.setattr(registry._REGISTRY, "_entries", dict(registry._REGISTRY._entries))
    monkeypatch.setattr(trial, "_PLANNERS", {})
    registry.register_planner(FailurePlanner.name)(FailurePlanner)
    run_benchmark(get_protocol("smoke-lift"), [FailurePlanner.name], tmp_path, backend="serial")
    rows = [json.loads(x) for x in (tmp_path / "results.jsonl").read_text().splitlines() if x]
    recs = [TrialRecord.from_dict(r) for r in rows if "planner" in r]
    got = {(r.requested_type, r.object_id): r for r in recs}
    assert {k: (r.failure_reason, r.executed_type, r.lift_success) for k, r in got.items()} == (
        FAILURES
    )
    for r in recs:
        assert not r.success and r.failure_reason != "none"
    # what ended before the approach has taken no simulated time; the others were simulated
    for key in (("power", LEGO), ("precision", LEGO)):
        assert got[key].diagnostics["trial"]["steps"] == 0, key
    assert got[("power", MUSTARD)].diagnostics["trial"]["steps"] > 0
    wrong = got[("precision", MUSTARD)]
    assert wrong.in_hand and wrong.diagnostics["trial"]["object_rise"] >= 0.05
    assert "smoke-failures plans nothing" in got[("power", PLANE)].diagnostics["error"]
