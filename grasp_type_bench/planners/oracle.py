"""The privileged oracle, named ``oracle``: each trial's ceiling, measured with the ground truth.

It is not a planner anyone could deploy: it reads the true object (mesh, pose) and simulates its
candidates on copies of the trial's start state (``info["privileged"]`` of a privileged env,
:class:`~grasp_type_bench.envs.privileged.PrivilegedState`). Per trial it samples top and side
grasps of the requested type around the true mesh (:mod:`.candidates`), rejects those the arm
cannot reach or that collide (the static check of :mod:`grasp_type_bench.sim.feasibility`,
cheap), simulates the feasible ones in sampled order, at most ``k``, and returns the first that
succeeds, else the best simulated one (by lift, then the object's rise). The env executes the
returned plan from the same state with the same executor, so its outcome is the simulated one:
the oracle's success on a trial says that the trial is *achievable* with this hand, controller
and physics. The benchmark marks its rows as a ceiling and keeps them out of the ranking.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from grasp_type_bench._linalg import matmul
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners.base import GraspPlan, resolve_grasp_type
from grasp_type_bench.planners.candidates import (
    CandidateConfig,
    GraspCandidate,
    sample_candidates,
)
from grasp_type_bench.planners.errors import PlannerInputError
from grasp_type_bench.planners.registry import register_planner
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.feasibility import Feasibility

__all__ = ["OraclePlanner"]

#: The second sampling stage's ranges: preshapes over nearly the whole joint ranges [rad]
#: (measured on the lego, the airplane and the pitcher: 3/5, 2/5, 3/5 poses won in precision and
#: 3/5, 5/5, 5/5 in power, against 1/5, 1/5, 4/5 and 1/5, 3/5, 5/5 with the first stage's,
#: ``benchmarks/bench_grasp_ceiling.py``).
WIDE_SAMPLER: dict[str, Any] = {
    "precision_preshape": [
        [-0.2, 0.2],
        [0.0, 1.5],
        [-0.2, 0.2],
        [0.0, 1.5],
        [-0.2, 0.2],
        [0.0, 1.5],
        [0.6, 1.396],
        [0.0, 1.16],
    ],
    "power_preshape": [
        [-0.2, 0.2],
        [0.0, 1.0],
        [-0.2, 0.2],
        [0.0, 1.0],
        [-0.2, 0.2],
        [0.0, 1.0],
        [0.6, 1.396],
        [0.0, 1.16],
    ],
}
#: Object mesh vertices the sampler works on (a seeded subsample of large scans).
_MAX_POINTS = 4000


def _positive_int(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ConfigError(f"oracle planner: {name} must be a positive integer, got {value!r}")
    return int(value)


@register_planner("oracle")
class OraclePlanner:
    """Best of ``k`` simulated candidates on the true object (privileged; module docstring).

    Args:
        k: Largest number of feasible candidates simulated per plan (at most half of them from
            the first stage). A trial stops at its first success, so a larger k only adds
            simulations to the trials that would fail.
        candidates: Candidates sampled per stage (feasible or not).
        object_clearance: Smallest hand-object distance at the grasp pose [m].
        table_clearance: Smallest palm-table distance at the grasp pose [m]
            (:class:`~grasp_type_bench.sim.feasibility.FeasibilityChecker`).
        sampler: Fields of :class:`~grasp_type_bench.planners.candidates.CandidateConfig` of the
            first sampling stage.
        wide: Fields of the second stage's config (used when the first finds no success): by
            default preshapes over nearly the whole joint ranges (fingers flexed up to 1.5 rad,
            the thumb less opposed), which low and large objects need (:data:`WIDE_SAMPLER`).
        seed: Seed of the sampling (same as :meth:`reset`).

    Raises:
        ConfigError: An invalid option.
    """

    name = "oracle"
    #: 1.1.0: k = 48 (was 12): on paper-resting power 85.0 -> 92.5 %; only trials that failed
    #: change (the first success is returned, the sampling does not depend on k)
    version = "1.1.0"
    #: Needs the trial's ground truth (the benchmark passes it only to such planners).
    privileged = True
    supported_types: tuple[GraspType, ...] = (GraspType.PRECISION, GraspType.POWER)

    def __init__(
        self,
        *,
        k: int = 48,
        candidates: int = 128,
        object_clearance: float = 0.0,
        table_clearance: float = 0.005,
        sampler: Mapping[str, Any] | None = None,
        wide: Mapping[str, Any] | None = None,
        seed: int | None = None,
    ) -> None:
        self.k = _positive_int("k", k)
        self.n_candidates = _positive_int("candidates", candidates)
        self.object_clearance = float(object_clearance)
        self.table_clearance = float(table_clearance)
        try:
            self.sampler = CandidateConfig(**dict(sampler or {}))
            self.wide = CandidateConfig(**{**WIDE_SAMPLER, **dict(wide or {})})
        except TypeError as exc:
            raise ConfigError(f"oracle planner: invalid sampler options: {exc}") from None
        self._rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        """Re-seed the candidate sampling."""
        self._rng = np.random.default_rng(seed)

    def _points(self, privileged: Any) -> np.ndarray:
        verts = np.asarray(privileged.asset.vertices, dtype=np.float64)
        if len(verts) > _MAX_POINTS:
            pick = np.random.default_rng(0).choice(len(verts), _MAX_POINTS, replace=False)
            verts = verts[np.sort(pick)]
        pose = np.asarray(privileged.object_pose)
        return np.asarray(matmul(verts, pose[:3, :3].T) + pose[:3, 3])  # BLAS-free: _linalg

    def feasible_candidates(
        self, privileged: Any, grasp_type: GraspType, verdicts: dict[str, int] | None = None
    ) -> Iterator[tuple[GraspCandidate, Feasibility | None]]:
        """The oracle's search, in order: every sampled candidate with its feasibility verdict
        (None when infeasible), stage by stage, until ``k`` feasible ones were given (the first
        stage gives at most half of them). ``verdicts`` counts the verdicts."""
        counts = {} if verdicts is None else verdicts
        points = self._points(privileged)
        robot = (0.0, 0.0) if privileged.arm else None
        given = 0
        for stage, config in enumerate((self.sampler, self.wide)):
            budget = (self.k + 1) // 2 if stage == 0 else self.k
            cands = sample_candidates(
                points, C.TABLE_TOP_Z, grasp_type, self._rng, self.n_candidates, config, robot
            )
            for cand in cands:
                if given >= budget:
                    break
                check = privileged.check(
                    cand.palm_pose, cand.preshape, self.object_clearance, self.table_clearance
                )
                counts[check.reason] = counts.get(check.reason, 0) + 1
                cand.params["stage"] = stage
                if check.ok:
                    given += 1
                yield cand, check if check.ok else None

    def plan(
        self,
        observation: Mapping[str, np.ndarray],
        grasp_type: GraspType | None = None,
        *,
        privileged: Any = None,
    ) -> GraspPlan:
        """The first successful of at most ``k`` simulated feasible candidates (else the best).

        Args:
            observation: The env observation (unused: the oracle reads the ground truth).
            grasp_type: The type to plan (default: power).
            privileged: ``info["privileged"]`` of a privileged env.

        Raises:
            PlannerInputError: No privileged state was given.
        """
        del observation
        start = time.perf_counter()
        if privileged is None:
            raise PlannerInputError(
                "planner 'oracle' needs the trial's privileged state: make the env with "
                "privileged=True and call plan(obs, grasp_type, privileged=info['privileged']); "
                "the benchmark does this for planners that declare privileged = True"
            )
        wanted = resolve_grasp_type(self.name, self.supported_types, grasp_type)
        gtype = GraspType.POWER if wanted is None else wanted
        verdicts: dict[str, int] = {}
        tried: list[tuple[tuple[float, float], GraspCandidate]] = []
        found: GraspCandidate | None = None
        first: GraspCandidate | None = None
        for cand, check in self.feasible_candidates(privileged, gtype, verdicts):
            first = first or cand
            if check is None:
                continue
            info = privileged.simulate(cand.to_action())
            tried.append(((float(info["success"]), float(info["object_rise"])), cand))
            if info["success"]:
                found = cand
                break
        if found is not None:
            chosen = found
        elif tried:
            chosen = max(tried, key=lambda t: t[0])[1]
        elif first is not None:
            chosen = first
        else:
            raise PlannerInputError(
                f"planner 'oracle': no candidate faces the object {privileged.object_id!r}"
            )
        return GraspPlan(
            grasp_type=gtype,
            palm_pose=chosen.palm_pose,
            preshape=np.clip(chosen.preshape, C.PRESHAPE_LIMITS[:, 0], C.PRESHAPE_LIMITS[:, 1]),
            score=1.0 if found is not None else 0.0,
            planning_time_s=time.perf_counter() - start,
            diagnostics={
                "found_success": found is not None,
                "simulated": len(tried),
                "feasible": verdicts.get("feasible", 0),
                "checked": sum(verdicts.values()),
                "verdicts": verdicts,
                "kind": chosen.kind,
                "params": chosen.params,
            },
        )
