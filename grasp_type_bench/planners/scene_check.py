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

from grasp_type_bench._linalg import norm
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
        coarse: Solve the IK of the path's ends only (pre-grasp, grasp, top of the lift): about
            three times cheaper than the trial's full waypoint path, which it nearly always
            predicts (``docs/planners.md``).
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

        config = coerce_config(TrialConfig, trial, "trial")
        if coarse:
            config = dataclasses.replace(config, approach_waypoints=1, lift_waypoints=1)
        self.arm = bool(arm)
        self.config = config
        protocol = physics_protocol(dict(physics) if isinstance(physics, Mapping) else physics)
        # the hand alone first (a collision is found in ~1 ms), then the arm (its IK dominates)
        self._scenes = [_Scene(False, protocol, config, object_clearance, table_clearance)]
        if self.arm:
            self._scenes.append(_Scene(True, protocol, config, object_clearance, table_clearance))

    def check(
        self,
        palm_pose: np.ndarray,
        preshape: np.ndarray,
        box: Any,
        hand_only: bool = False,
        skip_hand: bool = False,
    ) -> Feasibility:
        """Verdict on one plan against a perceived box.

        Args:
            palm_pose: (7,) palm pose in the world [m, unit quaternion (w, x, y, z)].
            preshape: (8,) preshape joints [rad].
            box: The object's box: anything with ``center`` (3,), ``rotation`` (3, 3) and
                ``extents`` (3,) [m] (perception's ``OrientedBox``).
            hand_only: Check the hand alone (no reach, no arm collisions; about 1 ms).
            skip_hand: With the arm, check the arm's scene only (the caller's ``hand_only``
                check of the same plan passed); without it, the hand's.
        """
        verdict = Feasibility("feasible")
        if hand_only:
            scenes = self._scenes[:1]
        elif skip_hand and self.arm:
            scenes = self._scenes[1:]
        else:
            scenes = self._scenes
        for scene in scenes:
            verdict = scene.check(palm_pose, preshape, box)
            if not verdict.ok:
                return verdict
        return verdict

    def clearance(
        self, palm_pose: np.ndarray, preshape: np.ndarray, box: Any
    ) -> tuple[float, float]:
        """Hand-box and palm-table distances at the grasp pose alone [m] (the hand's scene;
        capped at 5 cm): what a planner needs to search a standoff, in well under a
        millisecond."""
        scene = self._scenes[0]
        scene.place_box(box)
        out = scene.checker.clearance(scene.data, palm_pose, preshape)
        assert out is not None  # the floating hand reaches every pose
        return out

    def clears(self, palm_pose: np.ndarray, preshape: np.ndarray, box: Any) -> bool:
        """Whether the hand at the grasp pose alone keeps the checker's clearances from the box
        and the table (the last test of :meth:`check`, with early exits: cheaper than
        :meth:`clearance` when only the answer matters)."""
        scene = self._scenes[0]
        scene.place_box(box)
        out = scene.checker.clears(scene.data, palm_pose, preshape)
        assert out is not None  # the floating hand reaches every pose
        return out


class _Scene:
    """One planning scene (floating hand or arm) with the box stand-in."""

    def __init__(
        self,
        arm: bool,
        physics: PhysicsProtocol,
        config: TrialConfig,
        object_clearance: float,
        table_clearance: float,
    ) -> None:
        from grasp_type_bench.sim.scene import build_model

        self.model = build_model(_BoxStandIn(), arm=arm, physics=physics)
        self.data = mujoco.MjData(self.model)
        self._executor = GraspExecutor(self.model, arm=arm, config=config)
        self.checker = FeasibilityChecker(self._executor, object_clearance, table_clearance)
        self._geom = self.model.geom("perceived_box").id
        self._joint = self.model.joint(C.OBJECT_JOINT).qposadr[0]
        self._placed: tuple[bytes, ...] | None = None

    def place_box(self, box: Any) -> None:
        """Resize and move the stand-in to ``box`` (no work when it is already there)."""
        center = np.asarray(box.center, dtype=np.float64)
        rotation = np.asarray(box.rotation, dtype=np.float64)
        extents = np.asarray(box.extents, dtype=np.float64)
        key = (center.tobytes(), rotation.tobytes(), extents.tobytes())
        if key == self._placed:
            return
        self._placed = key
        half = np.maximum(0.5 * extents, 1e-3)
        self.model.geom_size[self._geom] = half
        self.model.geom_rbound[self._geom] = norm(half)
        self.model.geom_aabb[self._geom] = [0.0, 0.0, 0.0, *half]
        data = self.data
        mujoco.mj_resetData(self.model, data)
        tf = np.eye(4)
        tf[:3, :3], tf[:3, 3] = rotation, center
        data.qpos[self._joint : self._joint + 7] = matrix_to_pose(tf)
        self._executor.driver.park(data)
        mujoco.mj_forward(self.model, data)

    def check(self, palm_pose: np.ndarray, preshape: np.ndarray, box: Any) -> Feasibility:
        self.place_box(box)
        return self.checker.check(self.data, palm_pose, preshape)
