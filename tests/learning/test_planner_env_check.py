"""Learned planners refuse an env whose execution settings differ from their training data's."""

from __future__ import annotations

import dataclasses

import pytest

from grasp_type_bench.bench import trial as bench_trial
from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.learning.collection_worker import execution_protocol, protocol_differences
from grasp_type_bench.learning.errors import ProtocolMismatchError
from grasp_type_bench.planners import make_planner


def test_protocol_differences_name_nested_settings() -> None:
    a = {"arm": True, "trial": {"hold_time": 0.3, "close": {"finger_speed": 1.6}}}
    b = {"arm": True, "trial": {"hold_time": 0.5, "close": {"finger_speed": 0.8}}, "x": 1}
    assert protocol_differences(a, b) == ["trial.close.finger_speed", "trial.hold_time", "x"]
    assert protocol_differences(a, a) == []


@pytest.mark.parametrize("name", ["type-aware", "type-free"])
@pytest.mark.parametrize("protocol", ["paper", "paper-builtin", "smoke", "smoke-lift"])
def test_bundled_models_match_the_registered_benchmark_protocols(name: str, protocol: str) -> None:
    # The bundled models must be re-collected whenever a default of the trial, camera or
    # physics changes; this fails until they are.
    planner = make_planner(name)
    assert "execution_protocol" in planner.models.metadata
    planner.check_env_protocol(bench_trial.env_execution_protocol(get_protocol(protocol)))


def test_other_trial_settings_are_refused_with_the_differing_names() -> None:
    planner = make_planner("type-aware")
    slow = dataclasses.replace(get_protocol("smoke"), trial={"close": {"finger_speed": 0.8}})
    with pytest.raises(ProtocolMismatchError, match=r"\(trial\.close\.finger_speed differ\)"):
        planner.check_env_protocol(bench_trial.env_execution_protocol(slow))
    floating = execution_protocol({"arm": False})
    with pytest.raises(ProtocolMismatchError, match="arm, env_id differ"):
        planner.check_env_protocol(floating)
    # opting out
    make_planner("type-free", check_protocol=False).check_env_protocol(floating)


def test_the_benchmark_trial_runs_the_hook_once_per_planner_and_protocol() -> None:
    calls: list[dict] = []

    class Recording:
        def check_env_protocol(self, protocol: dict) -> None:
            calls.append(protocol)

    planner, smoke = Recording(), get_protocol("smoke")
    bench_trial._check_planner_env(planner, smoke)
    bench_trial._check_planner_env(planner, smoke)
    assert len(calls) == 1 and calls[0] == execution_protocol({"arm": True})
    bench_trial._check_planner_env(object(), smoke)  # planners without the hook are fine
