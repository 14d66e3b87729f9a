"""Feasibility of a plan in the *perceived* scene: what a real robot's motion planner knows.

A robot has its own kinematic and collision model, its table, and what its camera saw; not the
true object. :class:`PerceivedSceneChecker` builds that planning scene once (the robot of the env,
the table, and a box standing in for the object) and checks plans against the box that
perception fitted to the segmented cloud: reach of the whole path with the arm's IK, the
pre-grasp and approach collisions under the trial's own rule, and the hand's clearance from the
box and the table at the grasp pose (:class:`~grasp_type_bench.sim.feasibility.
FeasibilityChecker`). No privileged state is used; plugin planners and the learned planners use it
like the heuristic does::

    checker = PerceivedSceneChecker(arm=True)
    verdict = checker.check(plan.palm_pose, plan.preshape, features.table_box)
    if not verdict.ok: ...  # verdict.reason: unreachable, pregrasp_collision, ...

The box is the perception's upright box (``Features.table_box``): it covers the object's unseen
back up to the box's extent, so a plan that clears it clears the object, conservatively.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.executor import GraspExecutor, TrialConfig
from grasp_type_bench.sim.feasibility import Feasibility, FeasibilityChecker
from grasp_type_bench.sim.physics import PhysicsProtocol, physics_protocol
from grasp_type_bench.sim.poses import matrix_to_pose

__all__ = ["PerceivedSceneChecker"]


class _BoxStandIn:
    """The planning scene's object: one box geom, resized and moved per check."""

    object_id = "perceived/box"

    def add_to_body(self, spec: mujoco.MjSpec, body: mujoco.MjsBody) -> None:
        body.add_geom(
            name="perceived_box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.05], mass=0.1
        )


class PerceivedSceneChecker:
    """Checks plans against a perceived box, the table and the robot's own model.

    Args:
        arm: The hand on the LBR4 (True) or floating.
        trial: The env's trial settings (``TrialConfig`` or a dict of its fields; None: the
            defaults); the approach rule and the path come from them.
        physics: The env's physics protocol (name, dict or protocol; only the geometry matters).
        object_clearance: Smallest hand-box distance accepted at the grasp pose [m].
        table_clearance: Smallest palm-table distance accepted at the grasp pose [m].
        coarse: Solve the IK of the path's ends only (pre-grasp, grasp, top of the lift) and
            check the approach at its midpoint: about three times cheaper than the trial's full
            waypoint path, which it nearly always predicts (``docs/planners.md``).
    """

    def __init__(
        self,
        arm: bool = True,
        trial: TrialConfig | Mapping[str, Any] | None = None,
        physics: PhysicsProtocol | Mapping[str, Any] | str | None = None,
        object_clearance: float = 0.0,
        table_clearance: float = 0.005,
        coarse: bool = True,
    ) -> None:
        from grasp_type_bench.configs import coerce_config
        from grasp_type_bench.sim.scene import build_model

        config = coerce_config(TrialConfig, trial, "trial")
        if coarse:
            config = dataclasses.replace(config, approach_waypoints=2, lift_waypoints=1)
        self.arm = bool(arm)
        self.config = config
        self.model = build_model(_BoxStandIn(), arm=self.arm, physics=physics_protocol(physics))
        self._data = mujoco.MjData(self.model)
        self._executor = GraspExecutor(self.model, arm=self.arm, config=config)
        self._checker = FeasibilityChecker(self._executor, object_clearance, table_clearance)
        self._geom = self.model.geom("perceived_box").id
        self._joint = self.model.joint(C.OBJECT_JOINT).qposadr[0]

    def _place_box(self, center: np.ndarray, rotation: np.ndarray, extents: np.ndarray) -> None:
        half = np.maximum(0.5 * np.asarray(extents, dtype=np.float64), 1e-3)
        self.model.geom_size[self._geom] = half
        self.model.geom_rbound[self._geom] = float(np.linalg.norm(half))
        self.model.geom_aabb[self._geom] = [0.0, 0.0, 0.0, *half]
        data = self._data
        mujoco.mj_resetData(self.model, data)
        tf = np.eye(4)
        tf[:3, :3], tf[:3, 3] = rotation, center
        data.qpos[self._joint : self._joint + 7] = matrix_to_pose(tf)
        self._executor.driver.park(data)
        mujoco.mj_forward(self.model, data)

    def check(self, palm_pose: np.ndarray, preshape: np.ndarray, box: Any) -> Feasibility:
        """Verdict on one plan against a perceived box.

        Args:
            palm_pose: (7,) palm pose in the world [m, unit quaternion (w, x, y, z)].
            preshape: (8,) preshape joints [rad].
            box: The object's box: anything with ``center`` (3,), ``rotation`` (3, 3) and
                ``extents`` (3,) [m] (perception's ``OrientedBox``).
        """
        self._place_box(
            np.asarray(box.center, dtype=np.float64),
            np.asarray(box.rotation, dtype=np.float64),
            np.asarray(box.extents, dtype=np.float64),
        )
        return self._checker.check(self._data, palm_pose, preshape)
