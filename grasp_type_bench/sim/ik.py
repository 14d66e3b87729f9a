"""Arm inverse kinematics for the palm frame, with dm_control's maintained damped-least-squares
solver (``dm_control.utils.inverse_kinematics.qpos_from_site_pose``).

The solver has no joint limits, so solutions are checked against the LBR4 limits, and each solve is
seeded (the previous waypoint's solution, so the arm never flips branch between waypoints; then the
home configuration as a restart). The solver works on a private copy of the model, with contacts
and constraints disabled, so it never touches the simulation's state and its
``mj_fwdPosition`` calls compute kinematics only: with collisions left on they cost ~260 µs each
on 019 pitcher's 32 hulls (the object sits at the origin in the solver's copy), about 40 % of
the env's non-physics time per trial (``docs/performance.md``). The solutions are bit-identical:
kinematics do not depend on the collision pipeline.
"""

from __future__ import annotations

import copy
import logging
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.utils import inverse_kinematics as dm_ik

from grasp_type_bench.sim import constants as C

__all__ = ["ArmIK", "IKSolution"]


class _NoConvergenceFilter(logging.Filter):
    """Drops dm_control's per-solve "Failed to converge" warnings: an unconverged seed is an
    expected event here (the next seed is tried, and failure is reported as ``unreachable``)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "Failed to converge" not in record.getMessage()


logging.getLogger("absl").addFilter(_NoConvergenceFilter())

#: IK solutions kept per solver (a trial solves 11 waypoints, more with restarts).
_CACHE_SIZE = 512
#: Largest shoulder-to-wrist distance of the LBR4 [m]: the upper arm (d3 = 0.4) and the forearm
#: (d5 = 0.39) in line (lbr4.xml: shoulder = link2's origin, elbow = link4's, wrist = link6's).
ARM_REACH = 0.79


@dataclass(frozen=True)
class IKSolution:
    """Result of one IK solve.

    Attributes:
        qpos: (7,) arm joint angles [rad] (the best found, even on failure).
        success: Converged within tolerance and inside the joint limits.
        position_error: Palm position error [m].
        rotation_error: Palm orientation error [rad].
    """

    qpos: np.ndarray
    success: bool
    position_error: float
    rotation_error: float


class ArmIK:
    """IK for the palm site of the arm variant's model.

    Args:
        model: A compiled arm-variant scene (object or not: only robot joints are used).
        pos_tol: Accepted palm position error [m].
        rot_tol: Accepted palm orientation error [rad].
        max_steps: Solver iterations per seed.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        pos_tol: float = 2e-3,
        rot_tol: float = 0.02,
        max_steps: int = 100,
    ) -> None:
        kinematic = copy.copy(model)  # MjModel.__copy__ is a deep copy
        kinematic.opt.disableflags |= int(
            mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        )
        self._physics = dm_mujoco.Physics.from_model(dm_mujoco.wrapper.MjModel(kinematic))
        self._qadr = np.array([model.joint(j).qposadr[0] for j in C.ARM_JOINTS])
        self._limits = C.arm_joint_limits()
        self._pos_tol, self._rot_tol, self._max_steps = pos_tol, rot_tol, max_steps
        # bounded, least recently used first out: a long collection would otherwise keep every
        # trial's waypoints
        self._cache: OrderedDict[tuple[bytes, bytes], IKSolution] = OrderedDict()
        self._shoulder, self._wrist_in_palm = self._reach_geometry(model)

    @staticmethod
    def _reach_geometry(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
        """The shoulder point in the world and the wrist point in the palm-site frame (both
        independent of the joint angles: each lies on the axes of the joints next to it)."""
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        shoulder = data.body(f"{C.ARM_PREFIX}link2").xpos.copy()
        wrist = data.body(f"{C.ARM_PREFIX}link6").xpos
        site = data.site(C.PALM_SITE)
        return shoulder, site.xmat.reshape(3, 3).T @ (wrist - site.xpos)

    def out_of_reach(self, pos: np.ndarray, quat: np.ndarray) -> bool:
        """Whether no arm configuration can put the palm site at ``pos`` [m] with ``quat``: its
        wrist point would lie farther from the shoulder than the stretched arm (a necessary
        condition of reachability, exact up to the solver's position tolerance)."""
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.asarray(quat, dtype=np.float64) / np.linalg.norm(quat))
        wrist = np.asarray(pos, dtype=np.float64) + rot.reshape(3, 3) @ self._wrist_in_palm
        return bool(np.linalg.norm(wrist - self._shoulder) > ARM_REACH + self._pos_tol + 1e-3)

    def _errors(self, pos: np.ndarray, quat: np.ndarray) -> tuple[float, float]:
        site = self._physics.data.ptr.site(C.PALM_SITE)
        perr = float(np.linalg.norm(site.xpos - pos))
        cur = np.zeros(4)
        mujoco.mju_mat2Quat(cur, site.xmat)
        rerr = float(2.0 * np.arccos(min(1.0, abs(float(np.dot(cur, quat))))))
        return perr, rerr

    def solve(
        self,
        pos: Sequence[float] | np.ndarray,
        quat: Sequence[float] | np.ndarray,
        seeds: Sequence[Sequence[float] | np.ndarray] = (C.ARM_HOME_QPOS,),
    ) -> IKSolution:
        """Arm angles that put the palm site at ``pos`` [m] with orientation ``quat`` (w, x, y, z).

        Seeds are tried in order; the first within-limit converged solution wins. Results are
        cached per (target, seeds), so a repeated waypoint costs nothing.
        """
        target_pos = np.asarray(pos, dtype=np.float64)
        target_quat = np.asarray(quat, dtype=np.float64)
        target_quat = target_quat / np.linalg.norm(target_quat)
        key = (
            np.concatenate([target_pos, target_quat]).tobytes(),
            np.asarray(seeds, dtype=np.float64).tobytes(),
        )
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        best: IKSolution | None = None
        for seed in seeds:
            sol = self._solve_from(target_pos, target_quat, np.asarray(seed, dtype=np.float64))
            if sol.success:
                best = sol
                break
            if best is None or sol.position_error < best.position_error:
                best = sol
        assert best is not None
        self._cache[key] = best
        if len(self._cache) > _CACHE_SIZE:
            self._cache.popitem(last=False)
        return best

    def _solve_from(self, pos: np.ndarray, quat: np.ndarray, seed: np.ndarray) -> IKSolution:
        data = self._physics.data.ptr
        data.qpos[:] = 0.0
        data.qpos[self._qadr] = seed
        result = dm_ik.qpos_from_site_pose(
            self._physics,
            C.PALM_SITE,
            target_pos=pos,
            target_quat=quat,
            joint_names=list(C.ARM_JOINTS),
            tol=1e-10,
            max_steps=self._max_steps,
            inplace=True,
        )
        qpos = np.array(data.qpos[self._qadr])
        # wrap revolute angles into (-pi, pi] before the limit check (DLS may wind up)
        qpos = (qpos + np.pi) % (2 * np.pi) - np.pi
        data.qpos[self._qadr] = qpos
        mujoco.mj_kinematics(self._physics.model.ptr, data)
        perr, rerr = self._errors(pos, quat)
        within = bool(np.all(qpos >= self._limits[:, 0]) and np.all(qpos <= self._limits[:, 1]))
        ok = bool(result.success or (perr < self._pos_tol and rerr < self._rot_tol))
        ok = ok and within and perr < self._pos_tol and rerr < self._rot_tol
        return IKSolution(qpos=qpos, success=ok, position_error=perr, rotation_error=rerr)
