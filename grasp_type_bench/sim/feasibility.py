"""Static feasibility of a grasp plan: the checks a motion planner (MoveIt in the paper's lab)
makes before the robot moves, on a compiled scene.

A plan is feasible when the arm reaches its whole path (pre-grasp, approach, lift), the robot is
clear of the world at the pre-grasp and at every approach waypoint under the trial's own
approach rule (:meth:`~grasp_type_bench.sim.executor.GraspExecutor.approach_violation`), and, at
the grasp pose with the preshape, the hand keeps a clearance from the object and the table. The
check places the robot statically (no physics), on a private copy of the scene's state, so a
planner can test many candidates cheaply (about 1-3 ms each with the arm). The scene holds
whatever the checker is given as the object: the true object (the privileged oracle) or the
planner's own model of it (e.g. the perceived box).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.executor import GraspExecutor

__all__ = ["FEASIBILITY_REASONS", "Feasibility", "FeasibilityChecker"]

#: Verdicts of :meth:`FeasibilityChecker.check` (``"feasible"`` when the plan passes).
FEASIBILITY_REASONS: tuple[str, ...] = (
    "feasible",
    "unreachable",
    "pregrasp_collision",
    "approach_collision",
    "grasp_clearance",
)


@dataclass(frozen=True)
class Feasibility:
    """Verdict of one plan.

    Attributes:
        reason: One of :data:`FEASIBILITY_REASONS`.
        detail: What blocks it (a contact, a distance), empty when feasible.
        object_clearance: Smallest hand-object distance at the grasp pose [m] (negative:
            penetration), or None when the check stopped earlier.
        table_clearance: Smallest hand-table distance at the grasp pose [m], or None.
    """

    reason: str
    detail: str = ""
    object_clearance: float | None = None
    table_clearance: float | None = None

    @property
    def ok(self) -> bool:
        """Whether the plan is feasible."""
        return self.reason == "feasible"


class FeasibilityChecker:
    """Checks plans on the scene of an executor (its model, driver and trial settings).

    Args:
        executor: The executor of the scene to check in.
        object_clearance: Smallest hand-object distance accepted at the grasp pose [m]
            (0: touching is accepted, penetration is not).
        table_clearance: Smallest palm-table (or hand-table, see above) distance accepted at the
            grasp pose [m].
    The approach waypoints are checked with the trial's own rule (so fingers may touch the
    table when the trial lets them yield to it); at the grasp pose the palm keeps
    ``table_clearance`` from the table, and with ``digit_table_penetration_max`` set (no
    yielding) the fingers too.
    """

    def __init__(
        self,
        executor: GraspExecutor,
        object_clearance: float = 0.0,
        table_clearance: float = 0.005,
    ) -> None:
        self.executor = executor
        self.object_clearance = float(object_clearance)
        self.table_clearance = float(table_clearance)
        self._yield = executor.config.digit_table_penetration_max is None
        model = executor.model
        self._model = model
        self._data = mujoco.MjData(model)
        hand_bodies = {model.body(n).id for n in (*C.HAND_BODIES, C.HAND_ROOT_BODY)}
        collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
        body = model.geom_bodyid
        self._hand = np.flatnonzero(collides & np.isin(body, list(hand_bodies)))
        palm = [model.body(C.PALM_BODY).id, model.body(C.HAND_ROOT_BODY).id]
        self._palm = np.flatnonzero(collides & np.isin(body, palm))
        self._object = np.flatnonzero(collides & (body == model.body(C.OBJECT_BODY).id))
        self._table = np.array([model.geom(C.TABLE_GEOM).id])

    def _min_distance(
        self,
        data: mujoco.MjData,
        mine: np.ndarray,
        others: np.ndarray,
        cap: float,
        stop_below: float | None = None,
    ) -> tuple[float, str]:
        """Smallest signed distance between the geoms ``mine`` and ``others`` (capped) [m], and
        the body of ``mine`` it is measured from (empty when nothing is nearer than the cap).

        The pairs' bounding-sphere gaps are computed at once and the exact distances
        (``mj_geomDistance``) queried nearest gap first, until the next gap exceeds the best
        distance found: most pairs are far apart and never queried. With ``stop_below`` the
        search ends at the first pair nearer than that (the caller only asks whether the
        distance reaches it; the value returned is then an upper bound).
        """
        best, nearest = cap, -1
        pos, rbound = data.geom_xpos, self._model.geom_rbound
        diff = pos[mine][:, None, :] - pos[others][None, :, :]
        # elementwise squares and a 3-term sum: no BLAS (the same bits on every CPU)
        centre = np.sqrt((diff * diff).sum(axis=2))
        gaps = (centre - rbound[mine][:, None] - rbound[others][None, :]).ravel()
        n_others = len(others)
        for index in np.argsort(gaps, kind="stable"):
            if gaps[index] >= best:
                break
            h, o = int(mine[index // n_others]), int(others[index % n_others])
            dist = float(mujoco.mj_geomDistance(self._model, data, h, o, best, None))
            if dist < best:
                best, nearest = dist, h
                if stop_below is not None and best < stop_below:
                    break
        if nearest < 0:
            return best, ""
        return best, self._model.body(self._model.geom_bodyid[nearest]).name

    def _place_at_grasp(
        self, start: mujoco.MjData, palm_pose: np.ndarray, preshape: np.ndarray
    ) -> bool:
        """The robot placed (kinematics only) at the grasp pose in the scratch data; False when
        the pose is unreachable."""
        ex, data = self.executor, self._data
        mujoco.mj_copyData(data, self._model, start)
        targets = ex.driver.plan([np.asarray(palm_pose, dtype=np.float64)])
        if targets is None:
            return False
        hand = ex.hand_targets(np.asarray(preshape, dtype=np.float64))
        ex.place(data, targets[0], hand, static=True, collide=False)
        return True

    def clearance(
        self, start: mujoco.MjData, palm_pose: np.ndarray, preshape: np.ndarray
    ) -> tuple[float, float] | None:
        """Hand-object and (palm or hand)-table distances at the grasp pose alone [m] (capped at
        5 cm), or None when the pose is unreachable: the cheap part of :meth:`check`, for a
        planner searching a standoff."""
        if not self._place_at_grasp(start, palm_pose, preshape):
            return None
        data = self._data
        d_obj, _ = self._min_distance(data, self._hand, self._object, 0.05)
        d_table, _ = self._min_distance(
            data, self._palm if self._yield else self._hand, self._table, 0.05
        )
        return d_obj, d_table

    def clears(
        self, start: mujoco.MjData, palm_pose: np.ndarray, preshape: np.ndarray
    ) -> bool | None:
        """Whether the hand at the grasp pose keeps the checker's clearances from the object
        and the table (:meth:`check`'s last test, alone), or None when the pose is unreachable:
        :meth:`clearance` with early exits, several times cheaper when the hand is inside the
        object (the usual case while a planner searches a standoff)."""
        if not self._place_at_grasp(start, palm_pose, preshape):
            return None
        data, cap = self._data, 0.05
        d_obj, _ = self._min_distance(data, self._hand, self._object, cap, self.object_clearance)
        if d_obj < self.object_clearance:
            return False
        near_table = self._palm if self._yield else self._hand
        d_table, _ = self._min_distance(data, near_table, self._table, cap, self.table_clearance)
        return not d_table < self.table_clearance

    def check(
        self, start: mujoco.MjData, palm_pose: np.ndarray, preshape: np.ndarray
    ) -> Feasibility:
        """Check one plan from the scene state ``start`` (not changed).

        Args:
            start: The scene's state the trial would start from (object at rest).
            palm_pose: (7,) planned palm pose in the world [m, unit quaternion].
            preshape: (8,) preshape joints [rad].
        """
        ex, cfg, data = self.executor, self.executor.config, self._data
        mujoco.mj_copyData(data, self._model, start)
        path = ex.palm_path(np.asarray(palm_pose, dtype=np.float64))
        targets = ex.driver.plan(path)
        if targets is None:
            return Feasibility("unreachable")
        hand = ex.hand_targets(np.asarray(preshape, dtype=np.float64))
        # the trial teleports the robot to the pre-grasp: no finger may be in the table there
        targets, hit = ex.place_pregrasp(data, path, targets, hand, static=True)
        if hit is not None:
            return Feasibility("pregrasp_collision", hit.describe())
        n = cfg.approach_waypoints
        for k in range(1, n + 1):
            ex.place(data, targets[k], hand, static=True)
            hit = ex.approach_violation(data, cfg.backoff * (1.0 - k / n))
            if hit is not None:
                return Feasibility("approach_collision", hit.describe())
        cap = 0.05
        d_obj, near_obj = self._min_distance(data, self._hand, self._object, cap)
        near_table = self._palm if self._yield else self._hand
        d_table, near_tab = self._min_distance(data, near_table, self._table, cap)
        if d_obj < self.object_clearance or d_table < self.table_clearance:
            which, dist, body = (
                ("object", d_obj, near_obj)
                if d_obj < self.object_clearance
                else ("table", d_table, near_tab)
            )
            return Feasibility(
                "grasp_clearance",
                f"{body}/{which} distance {1000 * dist:.1f} mm at the grasp pose",
                d_obj,
                d_table,
            )
        return Feasibility("feasible", "", d_obj, d_table)
