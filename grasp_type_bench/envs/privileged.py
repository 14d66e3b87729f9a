"""The privileged (ground-truth) state of a trial, for oracle planners and analysis only.

An env made with ``privileged=True`` adds ``info["privileged"]``, a :class:`PrivilegedState`, to
what ``reset`` returns: the true object (id, settled pose, mesh and collision hulls), the compiled
scene and a snapshot of the trial's start state, with which a planner can check and simulate
candidate grasps on private copies. Ordinary planners never see it: the env leaves it out unless
asked, and the benchmark asks only for planners that declare ``privileged = True``, whose rows
the leaderboard marks as a ceiling (docs/benchmark.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from grasp_type_bench.envs.actions import parse_action
from grasp_type_bench.sim.executor import GraspExecutor
from grasp_type_bench.sim.feasibility import Feasibility, FeasibilityChecker

__all__ = ["PrivilegedState"]

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(frozen=True, eq=False)
class PrivilegedState:
    """Ground truth of one trial's start (``info["privileged"]`` of a privileged env).

    Attributes:
        object_id: The object's catalog id.
        object_pose: (4, 4) settled world pose of the object's mesh frame.
        asset: The loaded object (:class:`~grasp_type_bench.objects.ObjectAsset`: full mesh,
            collision hulls, mass properties).
        arm: Whether the hand is on the arm.
        model: The compiled scene (read it; never change it: the env simulates in it).
        executor: The env's trial executor on ``model`` (its config is the env's trial).
    """

    object_id: str
    object_pose: np.ndarray
    asset: Any
    arm: bool
    model: mujoco.MjModel
    executor: GraspExecutor
    _state: np.ndarray = field(repr=False)
    _checkers: dict[tuple[float, float], FeasibilityChecker] = field(
        default_factory=dict, repr=False
    )
    _start: list[mujoco.MjData] = field(default_factory=list, repr=False)

    @classmethod
    def capture(
        cls,
        object_id: str,
        object_pose: np.ndarray,
        asset: Any,
        arm: bool,
        executor: GraspExecutor,
        data: mujoco.MjData,
    ) -> PrivilegedState:
        """Snapshot the start state in ``data`` (the env's, after reset)."""
        model = executor.model
        state = np.empty(mujoco.mj_stateSize(model, _STATE))
        mujoco.mj_getState(model, data, state, _STATE)
        pose = np.array(object_pose, dtype=np.float64)
        pose.setflags(write=False)
        state.setflags(write=False)
        return cls(object_id, pose, asset, bool(arm), model, executor, state)

    def start_data(self) -> mujoco.MjData:
        """A new ``MjData`` in the trial's start state (the env's state after ``reset``)."""
        data = mujoco.MjData(self.model)
        mujoco.mj_setState(self.model, data, self._state, _STATE)
        mujoco.mj_forward(self.model, data)
        return data

    def simulate(self, action: dict[str, Any]) -> dict[str, Any]:
        """Run the trial of ``action`` on a copy of the start state; the env's ``step`` of the
        same action gives the same outcome (same model, state and executor).

        Returns:
            The outcome's ``info`` entries (:meth:`~grasp_type_bench.sim.outcome.TrialOutcome.
            to_info`).

        Raises:
            InvalidActionError: The action is invalid (as ``step`` raises).
        """
        parsed = parse_action(action)
        data = self.start_data()
        observer, self.executor.observer = self.executor.observer, None  # not the env's trial
        try:
            outcome = self.executor.execute(
                data, parsed.grasp_type, parsed.palm_pose, parsed.preshape
            )
        finally:
            self.executor.observer = observer
        return outcome.to_info()

    def check(
        self,
        palm_pose: np.ndarray,
        preshape: np.ndarray,
        object_clearance: float = 0.0,
        table_clearance: float = 0.005,
    ) -> Feasibility:
        """Static feasibility of a plan against the true object
        (:class:`~grasp_type_bench.sim.feasibility.FeasibilityChecker`)."""
        key = (float(object_clearance), float(table_clearance))
        checker = self._checkers.get(key)
        if checker is None:
            checker = self._checkers[key] = FeasibilityChecker(self.executor, *key)
        return checker.check(self._start_for_checks(), palm_pose, preshape)

    def _start_for_checks(self) -> mujoco.MjData:
        """The start state, made once for all checks (the checker copies it, never changes it)."""
        if not self._start:
            self._start.append(self.start_data())
        return self._start[0]
