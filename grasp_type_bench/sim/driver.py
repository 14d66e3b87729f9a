"""How the hand is moved: by the LBR4 arm (IK + joint servos) or floating (mocap + weld).

Both drivers turn a list of palm-site poses into control targets and feed them, interpolated, to
the simulation. A driver returns ``None`` from :meth:`RobotDriver.plan` when a pose is unreachable.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import mujoco
import numpy as np

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.ik import ArmIK
from grasp_type_bench.sim.poses import matrix_to_pose, pose_to_matrix, slerp

__all__ = ["ArmDriver", "FloatingDriver", "RobotDriver"]


class RobotDriver(Protocol):
    """Moves the palm through a sequence of targets."""

    def plan(
        self,
        palm_poses: Sequence[np.ndarray],
        accept: Callable[[np.ndarray], bool] | None = None,
    ) -> list[np.ndarray] | None:
        """Control targets for palm poses (7-vectors), or None when one is unreachable.

        ``accept`` (the arm only): a test of the first target (the pre-grasp configuration); the
        IK restart seeds are tried in order until a solution passes it, as a motion planner picks
        a collision-free configuration. None: the first converged solution.
        """

    def teleport(self, data: mujoco.MjData, target: np.ndarray) -> None:
        """Put the robot at a target at rest (as a collision-free motion planner would)."""

    def command(self, data: mujoco.MjData, start: np.ndarray, end: np.ndarray, t: float) -> None:
        """Set the control for the point at fraction ``t`` in [0, 1] between two targets."""

    def park(self, data: mujoco.MjData) -> None:
        """Move the robot out of the camera's view, at rest."""


class ArmDriver:
    """The hand on the LBR4: targets are (7,) joint angles from chained IK."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self._ik = ArmIK(model)
        self._qadr = np.array([model.joint(j).qposadr[0] for j in C.ARM_JOINTS])
        self._dadr = np.array([model.joint(j).dofadr[0] for j in C.ARM_JOINTS])
        self._act = np.array([model.actuator(a).id for a in C.ARM_ACTUATORS])
        self.last_errors: list[float] = []

    def plan(
        self,
        palm_poses: Sequence[np.ndarray],
        accept: Callable[[np.ndarray], bool] | None = None,
    ) -> list[np.ndarray] | None:
        if accept is None:
            return self._chain(palm_poses, [C.ARM_HOME_QPOS, *_RESTART_SEEDS])
        for seed in (C.ARM_HOME_QPOS, *_RESTART_SEEDS):
            sol = self._ik.solve(palm_poses[0][:3], palm_poses[0][3:7], seeds=[seed])
            if sol.success and accept(sol.qpos):
                out = self._chain(palm_poses, [seed])
                if out is not None:
                    return out
        return None

    def _chain(
        self, palm_poses: Sequence[np.ndarray], seeds: list[Sequence[float] | np.ndarray]
    ) -> list[np.ndarray] | None:
        """Chained IK: the first pose from ``seeds`` (in order), each next one from the last."""
        out: list[np.ndarray] = []
        self.last_errors = []
        if any(self._ik.out_of_reach(p[:3], p[3:7]) for p in palm_poses):
            return None  # beyond the stretched arm: no seed can solve it
        for pose in palm_poses:
            sol = self._ik.solve(pose[:3], pose[3:7], seeds=seeds)
            self.last_errors.append(sol.position_error)
            if not sol.success:
                return None
            out.append(sol.qpos)
            seeds = [sol.qpos]  # chain: the next waypoint starts from this one (no branch flips)
        return out

    def teleport(self, data: mujoco.MjData, target: np.ndarray) -> None:
        data.qpos[self._qadr] = target
        data.qvel[self._dadr] = 0.0
        data.ctrl[self._act] = target

    def command(self, data: mujoco.MjData, start: np.ndarray, end: np.ndarray, t: float) -> None:
        data.ctrl[self._act] = start + (end - start) * t

    def park(self, data: mujoco.MjData) -> None:
        self.teleport(data, np.asarray(C.ARM_PARK_QPOS))


#: IK restarts tried after the home configuration (elbow up/down, wrist flipped), [rad].
_RESTART_SEEDS: tuple[tuple[float, ...], ...] = (
    (0.0, 0.5, 0.0, 1.5, 0.0, -0.5, 0.0),
    (0.0, -0.5, 0.0, -1.5, 0.0, 0.5, 0.0),
    (0.0, 0.8, 0.0, 1.2, 0.0, 1.0, 0.0),
    (1.57, 0.5, 0.0, 1.5, 0.0, -0.5, 0.0),
    (-1.57, 0.5, 0.0, 1.5, 0.0, -0.5, 0.0),
)


class FloatingDriver:
    """The floating hand: targets are mocap poses; a weld pulls the hand's free body along."""

    def __init__(self, model: mujoco.MjModel) -> None:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        base = model.body("hand_floating_base").id
        base_tf = np.eye(4)
        base_tf[:3, :3] = data.xmat[base].reshape(3, 3)
        base_tf[:3, 3] = data.xpos[base]
        palm_tf = np.eye(4)
        site = data.site(C.PALM_SITE)
        palm_tf[:3, :3] = site.xmat.reshape(3, 3)
        palm_tf[:3, 3] = site.xpos
        # the base pose in the palm frame, with MuJoCo's products (not numpy's BLAS)
        self._palm_to_base = np.eye(4)
        rot, offset = np.zeros((3, 3)), np.zeros(3)
        mujoco.mju_mulMatTMat(rot, np.ascontiguousarray(palm_tf[:3, :3]), base_tf[:3, :3].copy())
        mujoco.mju_mulMatTVec3(offset, palm_tf[:3, :3].flatten(), base_tf[:3, 3] - palm_tf[:3, 3])
        self._palm_to_base[:3, :3], self._palm_to_base[:3, 3] = rot, offset
        self._mocap = int(model.body(C.MOCAP_BODY).mocapid[0])
        joint = model.joint("hand_free")
        self._qadr, self._dadr = int(joint.qposadr[0]), int(joint.dofadr[0])

    def plan(
        self,
        palm_poses: Sequence[np.ndarray],
        accept: Callable[[np.ndarray], bool] | None = None,
    ) -> list[np.ndarray] | None:
        # One hand pose per palm pose: there is no other configuration to choose.
        del accept
        out = []
        for p in palm_poses:
            hand = np.zeros((4, 4))
            mujoco.mju_mulMatMat(hand, pose_to_matrix(p), self._palm_to_base)
            out.append(matrix_to_pose(hand))
        return out

    def teleport(self, data: mujoco.MjData, target: np.ndarray) -> None:
        data.qpos[self._qadr : self._qadr + 7] = target
        data.qvel[self._dadr : self._dadr + 6] = 0.0
        data.mocap_pos[self._mocap] = target[:3]
        data.mocap_quat[self._mocap] = target[3:7]

    def command(self, data: mujoco.MjData, start: np.ndarray, end: np.ndarray, t: float) -> None:
        data.mocap_pos[self._mocap] = start[:3] + (end[:3] - start[:3]) * t
        data.mocap_quat[self._mocap] = slerp(start[3:7], end[3:7], t)

    def park(self, data: mujoco.MjData) -> None:
        park = np.array([0.0, 0.0, 1.5, 1.0, 0.0, 0.0, 0.0])
        self.teleport(data, park)
