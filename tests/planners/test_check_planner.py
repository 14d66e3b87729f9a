"""The public planner contract check (``check_planner``, ``grasp-type-bench check-planner``), and
the benchmark's refusal of a plan whose type differs from the requested one."""

from __future__ import annotations

import json

import pytest

from grasp_type_bench.cli import main
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners import HeuristicPlanner, check_planner


class OrPowerPlanner(HeuristicPlanner):
    """A plugin bug: ``grasp_type or GraspType.POWER`` turns PRECISION (0, falsy) into POWER."""

    def plan(self, observation, grasp_type=None):  # type: ignore[no-untyped-def]
        return super().plan(observation, grasp_type or GraspType.POWER)


class UnseededPlanner(HeuristicPlanner):
    """Ignores the seed of ``reset``: not deterministic."""

    def reset(self, seed=None):  # type: ignore[no-untyped-def]
        super().reset(None)

    def plan(self, observation, grasp_type=None):  # type: ignore[no-untyped-def]
        plan = super().sample(observation, 1, grasp_type)[0]
        return plan


def _by_name(report):  # type: ignore[no-untyped-def]
    return {c.name: c for c in report.checks}


def test_the_heuristic_passes(standard_observation) -> None:
    report = check_planner(HeuristicPlanner(), observations=[("box", standard_observation)])
    assert report.ok, report.lines()
    names = list(_by_name(report))
    assert names[0] == "declares name, version, supported_types"
    assert "plan(box, 'precision') is a valid precision plan" in names
    assert "deterministic for seed 0" in names
    assert report.lines()[-1] == "planner 'heuristic': every check passed"


def test_a_plan_of_another_type_fails_the_check(standard_observation) -> None:
    report = check_planner(OrPowerPlanner(), observations=[("box", standard_observation)])
    assert not report.ok
    failed = _by_name(report)["plan(box, 'precision') is a valid precision plan"]
    assert not failed.passed
    assert failed.detail.startswith("asked for 'precision', returned a 'power' plan")
    assert "GraspType.PRECISION is 0" in failed.detail
    assert _by_name(report)["plan(box, 'power') is a valid power plan"].passed


def test_an_unseeded_planner_fails_determinism(standard_observation) -> None:
    report = check_planner(UnseededPlanner(), observations=[("box", standard_observation)])
    check = _by_name(report)["deterministic for seed 0"]
    assert not check.passed and "does not replay" in check.detail


def test_bad_members_are_reported_not_raised(standard_observation) -> None:
    planner = HeuristicPlanner()
    planner.version = ""  # type: ignore[misc]
    report = check_planner(planner, observations=[("box", standard_observation)])
    assert [c.passed for c in report.checks] == [False]
    assert "version must be a non-empty string" in report.checks[0].detail


def test_check_planner_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-planner", "heuristic"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "PASS  builds with make_planner"
    assert any(line.startswith("PASS  plan(builtin/mug seed 1, 'power')") for line in out)
    assert out[-1] == "planner 'heuristic': every check passed"


def test_the_bench_refuses_a_plan_of_another_type() -> None:
    from grasp_type_bench.bench import trial
    from grasp_type_bench.bench.identity import identity_of
    from grasp_type_bench.bench.protocol import get_protocol
    from grasp_type_bench.bench.records import TrialRecord
    from grasp_type_bench.bench.runner import make_task

    key = json.dumps(["or-power", {}], sort_keys=True)
    planner = OrPowerPlanner()  # what make_planner would build for a plugin, with its identity
    trial._PLANNERS[key] = (planner, identity_of(planner, "or-power", {}).to_dict())
    try:
        task = make_task(get_protocol("smoke"), "or-power", "precision", "builtin/chips_can", 0, 0)
        record = TrialRecord.from_dict(trial.run_trial(task))
    finally:
        del trial._PLANNERS[key]
    assert record.failure_reason == "planning_failed" and not record.success
    assert record.planned_type == "power" and record.executed_type == "none"
    assert record.diagnostics["plan_type_mismatch"] is True
    assert record.diagnostics["error"] == (
        "planner 'or-power' returned a 'power' plan when 'precision' was requested; not executed"
    )
