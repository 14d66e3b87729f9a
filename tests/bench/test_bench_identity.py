"""Planner identity end to end: a registered plugin whose version, kwargs or model file change.

The trial function of this module builds the planner through the registry in the worker (as the
real trial function does, with its identity check) and takes the outcome from the synthetic
trial function, so the checks run in a fraction of a second per trial without the simulator.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest

from grasp_type_bench.bench.errors import PlannerChangedError
from grasp_type_bench.bench.identity import PlannerIdentity, identity_of, registered_identity
from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.runner import run_benchmark
from grasp_type_bench.bench.store import read_results
from grasp_type_bench.bench.synthetic import synthetic_trial
from grasp_type_bench.errors import GraspTypeBenchError
from grasp_type_bench.grasp_types import GraspType

SMOKE = get_protocol("smoke")
NAME = "bump-test"


class BumpPlanner:
    """A plugin planner with a version and an optional model file (it never plans here)."""

    name = NAME
    version = "1.0"
    supported_types = (GraspType.PRECISION, GraspType.POWER)

    def __init__(self, model_path: str | None = None, noise: float = 0.0) -> None:
        self.model_path = model_path
        self.noise = noise

    def reset(self, seed: int | None = None) -> None:
        pass

    def plan(self, observation: Any, grasp_type: Any = None) -> Any:  # pragma: no cover
        raise NotImplementedError


def plugin_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    """Build the planner like the real trial function (checking the identity), outcome synthetic."""
    from grasp_type_bench.bench.trial import _get_planner

    _planner, identity = _get_planner(
        task["planner"], task.get("planner_kwargs") or {}, task.get("planner_identity")
    )
    return synthetic_trial({**task, "planner_kwargs": {}, "planner_identity": identity})


@pytest.fixture
def plugin(monkeypatch: pytest.MonkeyPatch) -> Iterator[type[BumpPlanner]]:
    from grasp_type_bench.bench import trial
    from grasp_type_bench.planners import available_planners, registry

    available_planners()  # discover the built-ins and entry points first
    monkeypatch.setattr(registry._REGISTRY, "_entries", dict(registry._REGISTRY._entries))
    monkeypatch.setattr(trial, "_PLANNERS", {})  # planners built by earlier runs
    registry.register_planner(NAME)(BumpPlanner)
    yield BumpPlanner


def _run(out: Path, kwargs: Mapping[str, Any] | None = None, **options: Any) -> Any:
    return run_benchmark(
        SMOKE,
        [NAME],
        out,
        backend="serial",
        trial_fn=plugin_trial,
        planner_kwargs={NAME: dict(kwargs or {})},
        **options,
    )


def test_a_version_bump_is_refused_then_rerun(
    plugin: type[BumpPlanner], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert _run(tmp_path).n_run == 4
    assert _run(tmp_path).n_run == 0  # unchanged: resumed, nothing to do
    monkeypatch.setattr(plugin, "version", "2.0")
    with pytest.raises(PlannerChangedError) as info:
        _run(tmp_path)
    text = str(info.value)
    assert f"holds 4 trials of planner {NAME!r} identity " in text
    assert "version 1.0 -> 2.0" in text and "--rerun-changed" in text
    summary = _run(tmp_path, rerun_changed=True)
    assert (summary.n_run, summary.n_skipped, summary.superseded) == (4, 0, {NAME: 4})
    records = read_results(tmp_path).records
    assert {r.planner_version for r in records} == {"2.0"} and len(records) == 4
    assert (tmp_path / "superseded.jsonl").read_text().count('"planner_version":"1.0"') == 4


def test_changed_kwargs_or_model_file_are_refused(
    plugin: type[BumpPlanner], tmp_path: Path
) -> None:
    model = tmp_path / "model.npz"
    model.write_bytes(b"weights v1")
    out = tmp_path / "run"
    assert _run(out, {"model_path": str(model)}).n_run == 4
    with pytest.raises(PlannerChangedError, match=r'kwargs \{"model_path":".*"\} -> .*"noise":0.5'):
        _run(out, {"model_path": str(model), "noise": 0.5})
    model.write_bytes(b"weights v2")  # retrained in place: same path, same kwargs
    with pytest.raises(PlannerChangedError, match=r"model_sha256 [0-9a-f]{12} -> [0-9a-f]{12}"):
        _run(out, {"model_path": str(model)})


def test_identity_covers_version_package_model_and_kwargs(
    plugin: type[BumpPlanner], tmp_path: Path
) -> None:
    model = tmp_path / "m.bin"
    model.write_bytes(b"a")
    base = registered_identity(NAME, {"model_path": str(model)})
    assert base.model_sha256 == "ca978112ca1bbdcafac231b39a23dc4da786eff8147c4e72b9807785afee48bb"
    assert base.version == "1.0" and not base.privileged
    assert PlannerIdentity.from_dict(base.to_dict()) == base
    other_kwargs = registered_identity(NAME, {"model_path": str(model), "noise": 0.1})
    assert other_kwargs.digest != base.digest
    import dataclasses

    assert dataclasses.replace(base, package_version="9.9").digest != base.digest
    # the built-in learned planners are identified by their bundled model file
    learned = registered_identity("type-free", {})
    assert learned.model_sha256 is not None and len(learned.model_sha256) == 64
    assert registered_identity("heuristic", {}).model_sha256 is None


def test_a_planner_that_changed_during_the_run_raises_in_the_worker(
    plugin: type[BumpPlanner],
) -> None:
    from grasp_type_bench.bench.trial import _get_planner

    stale = identity_of(BumpPlanner(), NAME, {}).to_dict()
    BumpPlanner.version = "1.1"
    try:
        with pytest.raises(GraspTypeBenchError, match="changed during the run"):
            _get_planner(NAME, {}, stale)
    finally:
        BumpPlanner.version = "1.0"
