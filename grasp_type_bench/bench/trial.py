"""The real trial function: one benchmark task in GraspType-v0 with a registered planner.

Each worker process keeps one env per (env id, physics, spawn region) and one planner per
(name, kwargs); scenes are compiled once per object, for the objects this worker runs. The env is
reset with the pose seed before each trial, which restores the identical simulator state
(tested); the depth image of an (object, pose) is rendered by the first of its trials and reused
by the others (``reset(options={"reuse_observation": True})``; the runner sends a pose's tasks to
one worker in order), and perception memoises its result for that image
(:func:`~grasp_type_bench.perception.extract_features`), so one pose is rendered and perceived
once for every planner and type, and every planner sees byte-identical inputs.

The record carries the task's planner identity; a planner built here whose identity differs from
the task's (its model file changed during the run) raises instead of recording.

Success means the same here as in the env (:func:`outcome_fields`): a plan of another type
than the requested one is refused before it runs, so the env's verdict against the action's
type is the verdict against the requested type.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from grasp_type_bench.bench.protocol import BenchmarkProtocol
from grasp_type_bench.bench.records import RECORD_SCHEMA_VERSION, collect_provenance
from grasp_type_bench.envs.grasp_type_env import GraspTypeEnv
from grasp_type_bench.errors import GraspTypeBenchError, InvalidActionError, SegmentationError
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.planners.errors import NoFeasiblePlanError

__all__ = [
    "env_execution_protocol",
    "make_env",
    "outcome_fields",
    "protocol_observations",
    "run_trial",
    "run_trial_in",
    "warm_up",
]

_ENVS: dict[str, gym.Env] = {}
_PLANNERS: dict[str, tuple[Any, dict[str, Any]]] = {}
_CHECKED: set[tuple[int, str]] = set()
_PROTOCOLS: dict[str, BenchmarkProtocol] = {}


def _env_kwargs(protocol: BenchmarkProtocol) -> dict[str, Any]:
    region = protocol.spawn_region
    if region.yaw_range[1] - region.yaw_range[0] < 2 * math.pi - 1e-6:
        raise GraspTypeBenchError(
            f"protocol {protocol.name!r}: yaw_range {region.yaw_range} is not supported by "
            f"{protocol.env_id}, which samples the full yaw circle"
        )
    (cx, cy), (sx, sy) = region.center_xy, region.size_xy
    return {
        "spawn_region": [[cx - sx / 2, cx + sx / 2], [cy - sy / 2, cy + sy / 2]],
        "physics": protocol.physics_protocol,
        "trial": dict(protocol.trial or {}),
        "camera": dict(protocol.camera or {}),
        "placement": protocol.placement,
    }


def _get_env(protocol: BenchmarkProtocol, object_id: str, privileged: bool = False) -> gym.Env:
    kwargs = _env_kwargs(protocol)
    # privileged planners get an env of their own: the ground truth never reaches another one
    key = json.dumps([protocol.env_id, kwargs, privileged], sort_keys=True)
    env = _ENVS.get(key)
    if env is None:
        env = _ENVS[key] = make_env(protocol, [object_id], privileged=privileged)
    return env


def make_env(protocol: BenchmarkProtocol, object_ids: Sequence[str], **options: Any) -> gym.Env:
    """An env with the protocol's settings, as the benchmark's trials run in (``options``: more
    ``gym.make`` keyword arguments, e.g. ``privileged`` or a render mode). Its terminal
    observation is not rendered: the trials never read it."""
    return gym.make(
        protocol.env_id,
        object_ids=list(object_ids),
        final_observation="initial",
        **options,
        **_env_kwargs(protocol),
    )


def warm_up() -> None:
    """Import what every first trial needs (the planner registry with its built-in planners,
    the object loader with trimesh, perception with scipy.spatial), so that a worker does it
    while the parent is still preparing the run."""
    import importlib

    from grasp_type_bench.planners import available_planners

    for module in ("grasp_type_bench.objects.loader", "grasp_type_bench.perception"):
        importlib.import_module(module)

    available_planners()


def is_privileged(planner: Any) -> bool:
    """Whether a planner declares that it needs the trial's ground truth (``privileged = True``):
    the bench then passes ``privileged=info["privileged"]`` to its ``plan``; to no other."""
    return getattr(planner, "privileged", False) is True


def env_execution_protocol(protocol: BenchmarkProtocol) -> dict[str, Any]:
    """The execution settings of the env a protocol's trials run in (no spawn region)."""
    from grasp_type_bench.learning.collection_worker import execution_protocol

    return execution_protocol({**_env_kwargs(protocol), "arm": protocol.env_id == "GraspType-v0"})


def _protocol(task: Mapping[str, Any]) -> BenchmarkProtocol:
    """The task's protocol, parsed once per protocol hash (parsing validates every field)."""
    key = str(task["protocol_hash"])
    protocol = _PROTOCOLS.get(key)
    if protocol is None:
        protocol = _PROTOCOLS[key] = BenchmarkProtocol.from_dict(task["protocol"])
    return protocol


def _check_planner_env(
    planner: Any, protocol: BenchmarkProtocol, protocol_hash: str | None = None
) -> None:
    """Call the planner's optional hooks ``bind_env`` (the env it plans for: arm, trial,
    physics) and ``check_env_protocol``, once per planner and protocol."""
    key = (id(planner), protocol_hash or protocol.hash())
    if key in _CHECKED:
        return
    execution = env_execution_protocol(protocol)
    for hook in ("bind_env", "check_env_protocol"):
        fn = getattr(planner, hook, None)
        if callable(fn):
            fn(execution)
    _CHECKED.add(key)


def _get_planner(
    name: str, kwargs: Mapping[str, Any], identity: Mapping[str, Any] | None
) -> tuple[Any, dict[str, Any]]:
    """The planner and its identity dict (checked against the task's, when it has one)."""
    from grasp_type_bench.bench.identity import identity_of
    from grasp_type_bench.planners import make_planner

    key = json.dumps([name, kwargs], sort_keys=True)
    entry = _PLANNERS.get(key)
    stale = (
        entry is not None and identity is not None and identity.get("digest") != entry[1]["digest"]
    )
    if entry is None or stale:  # a cached planner of another identity is built again
        planner = make_planner(name, **dict(kwargs))
        entry = _PLANNERS[key] = (planner, identity_of(planner, name, kwargs).to_dict())
    if identity is not None and identity.get("digest") != entry[1]["digest"]:
        raise GraspTypeBenchError(
            f"planner {name!r} built in this worker has identity {entry[1]} but the run started "
            f"with {dict(identity)} (its version or model file changed during the run); "
            "run the benchmark again"
        )
    return entry


def _observe(
    env: gym.Env, object_id: str, pose_seed: int
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    # the trials of one pose share one render; the reset itself is repeated in full, so each
    # trial (and a privileged planner's ground truth) starts from the identical, fresh state
    return env.reset(seed=pose_seed, options={"object": object_id, "reuse_observation": True})


def protocol_observations(
    protocol: BenchmarkProtocol | str,
    object_ids: Sequence[str] | None = None,
    poses: Sequence[int] | None = None,
) -> Iterator[tuple[str, int, dict[str, np.ndarray]]]:
    """The observations a planner gets in a benchmark run of ``protocol``, pose by pose.

    For each object (the protocol's, or ``object_ids``) and each pose index (every one of the
    protocol's, or ``poses``): ``(object_id, pose_index, observation)``, rendered in an env with
    the protocol's settings and reset with the pose's seed, as the runner renders it, so a
    planner gets the inputs of its benchmark trials (the same bytes). For timing or debugging a
    planner outside the runner (``benchmarks/bench_planning.py``). One env for the whole
    iteration, closed at its end; the arrays are copies.

    Raises:
        ConfigError: A pose index outside the protocol's range.
        UnknownProtocolError: No protocol of that name.
    """
    from grasp_type_bench.bench.protocol import get_protocol
    from grasp_type_bench.bench.runner import resolve_object_ids
    from grasp_type_bench.errors import ConfigError

    proto = get_protocol(protocol) if isinstance(protocol, str) else protocol
    ids = list(object_ids) if object_ids is not None else list(resolve_object_ids(proto))
    indices = list(range(proto.poses_per_object)) if poses is None else [int(k) for k in poses]
    bad = [k for k in indices if not 0 <= k < proto.poses_per_object]
    if bad:
        raise ConfigError(
            f"pose index {bad[0]} is outside the poses 0..{proto.poses_per_object - 1} of "
            f"protocol {proto.name!r}"
        )
    if not ids:
        return
    env = make_env(proto, ids)
    try:
        for oid in ids:
            for k in indices:
                obs, _ = _observe(env, oid, proto.pose_seed(oid, k))
                yield oid, k, {name: np.array(value) for name, value in obs.items()}
    finally:
        env.close()


def _asset_hashes(env: gym.Env, object_id: str) -> dict[str, str]:
    unwrapped: GraspTypeEnv = env.unwrapped  # type: ignore[assignment]
    provenance = getattr(unwrapped.object_asset(object_id), "provenance", {}) or {}
    # the asset's provenance holds the mesh SHA-256 (datasets) or the recipe (built-ins) and
    # the decomposition parameters: its hash identifies the simulated geometry
    blob = json.dumps(provenance, sort_keys=True, default=str)
    return {object_id: hashlib.sha256(blob.encode()).hexdigest()}


def outcome_fields(info: Mapping[str, Any], requested: GraspType) -> dict[str, Any]:
    """The record's outcome entries from the env's ``step`` info of an executed plan.

    One meaning of success for env and bench: the env judges a trial against the type its
    action asked for (``info["planned_type"]``: ``type_match``, ``success``, ``wrong_type``),
    and the bench executes only plans of the requested type (a plan of another type is refused
    before the env sees it), so the env's verdict is the record's: ``type_match`` is
    ``executed_type == requested_type`` and ``success`` a lift with the requested type.

    Raises:
        GraspTypeBenchError: ``info`` is of an action of another type than ``requested``.
    """
    if info["planned_type"] != requested.label:
        raise GraspTypeBenchError(
            f"the env judged a {info['planned_type']!r} action, but {requested.label!r} was "
            "requested: only plans of the requested type are executed"
        )
    return {
        "executed_type": str(info["executed_type"]),
        "lift_success": bool(info["lift_success"]),
        "in_hand": bool(info["in_hand"]),
        "type_match": bool(info["type_match"]),
        "success": bool(info["success"]),
        "failure_reason": str(info["failure_reason"]),
        "sim_time_s": float(info["sim_time"]),
    }


def run_trial(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run one task (see :func:`grasp_type_bench.bench.runner.make_task`); returns a record dict."""
    return run_trial_in(None, task)


def run_trial_in(env: gym.Env | None, task: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`run_trial` in ``env`` (None: this worker's env for the task's protocol). A given
    env must be made by :func:`make_env` with ``object_ids`` holding the task's object and
    ``privileged`` as the planner declares (:func:`is_privileged`); e.g.
    one that records the trial's frames (:mod:`grasp_type_bench.bench.replay`)."""
    start = time.perf_counter()
    protocol = _protocol(task)
    object_id = str(task["object_id"])
    requested = parse_grasp_type(task["requested_type"])
    planner, identity = _get_planner(
        str(task["planner"]), task.get("planner_kwargs") or {}, task.get("planner_identity")
    )
    privileged = is_privileged(planner)
    if env is None:
        env = _get_env(protocol, object_id, privileged)
    obs, info = _observe(env, object_id, int(task["pose_seed"]))
    if privileged and "privileged" not in info:
        raise GraspTypeBenchError(
            f"planner {task['planner']!r} is privileged but its env gave no ground truth"
        )
    _check_planner_env(planner, protocol, str(task["protocol_hash"]))
    planner.reset(seed=int(task["planner_seed"]))
    record: dict[str, Any] = {
        "schema_version": RECORD_SCHEMA_VERSION,
        "protocol_name": protocol.name,
        "protocol_hash": task["protocol_hash"],
        "planner": task["planner"],
        "planner_version": str(identity["version"]),
        "planner_identity": identity,
        "requested_type": requested.label,
        "object_id": object_id,
        "pose_index": int(task["pose_index"]),
        "trial_index": int(task["trial_index"]),
        "pose_seed": int(task["pose_seed"]),
        "planner_seed": int(task["planner_seed"]),
        "planned_type": "none",
        "executed_type": "none",
        "lift_success": False,
        "in_hand": False,
        "type_match": False,
        "success": False,
        "score": None,
        "sim_time_s": 0.0,
        "diagnostics": {},
        "provenance": collect_provenance(protocol.physics_protocol, _asset_hashes(env, object_id)),
    }
    t_plan = time.perf_counter()
    try:
        if privileged:
            plan = planner.plan(obs, grasp_type=requested, privileged=info["privileged"])
        else:
            plan = planner.plan(obs, grasp_type=requested)
    except SegmentationError as exc:
        record.update(failure_reason="segmentation_failed", diagnostics={"error": str(exc)})
        plan = None
    except NoFeasiblePlanError as exc:
        record.update(
            failure_reason="no_feasible_plan",
            diagnostics={"error": str(exc), "verdicts": dict(exc.verdicts)},
        )
        plan = None
    except GraspTypeBenchError as exc:
        record.update(failure_reason="planning_failed", diagnostics={"error": str(exc)})
        plan = None
    record["planning_time_s"] = time.perf_counter() - t_plan
    if plan is not None:
        record.update(
            planned_type=plan.grasp_type.label,
            score=None if plan.score is None else float(plan.score),
        )
        if plan.grasp_type != requested:
            # A plan of another type does not answer the task (e.g. a plugin's
            # `grasp_type or GraspType.POWER`, PRECISION being 0): refused, never executed.
            record.update(
                failure_reason="planning_failed",
                diagnostics={
                    "plan": dict(plan.diagnostics),
                    "plan_type_mismatch": True,
                    "error": f"planner {task['planner']!r} returned a {plan.grasp_type.label!r} "
                    f"plan when {requested.label!r} was requested; not executed",
                },
            )
            plan = None
    if plan is not None:
        try:
            _obs, _reward, _term, _trunc, info = env.step(plan.to_action())
        except InvalidActionError as exc:
            # A plan outside the action space is this planner's failed trial, not the run's end
            # (e.g. an unbounded ablation of MAP inference sending the palm metres away).
            record.update(
                failure_reason="planning_failed",
                diagnostics={"plan": dict(plan.diagnostics), "error": str(exc)},
            )
            plan = None
    if plan is not None:
        record.update(
            outcome_fields(info, requested),
            diagnostics={
                "plan": dict(plan.diagnostics),
                # what the env executed: the plan's palm pose and preshape (on their 1e-7 grid)
                "action": {
                    "palm_pose": plan.palm_pose.tolist(),
                    "preshape": plan.preshape.tolist(),
                },
                "trial": {k: info[k] for k in ("contacts", "object_rise", "steps", "detail")},
            },
        )
    record["wall_time_s"] = time.perf_counter() - start
    return record
