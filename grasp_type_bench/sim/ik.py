"""Arm inverse kinematics for the palm frame: damped least squares, as dm_control's
``qpos_from_site_pose`` (the same steps, damping, step cap and stopping rules), computed with
MuJoCo's own linear algebra (``mju_mulMatMatT``, ``mju_cholFactor``/``mju_cholSolve``,
``mju_norm``) instead of numpy's.

Why not dm_control's function itself: it solves each step with ``numpy.linalg`` (LAPACK), whose
result depends on the BLAS kernel the CPU selects (OpenBLAS picks SkylakeX, Haswell, ... at
load time). The 7-DoF arm is redundant, so a 1e-16 difference in one step moves the converged
solution along the null space: on 100 random palm targets every solution differed between the
default and ``OPENBLAS_CORETYPE=Haswell``, the 64 reachable ones by up to 1.5e-2 rad, and trial
outcomes with them. MuJoCo's routines are plain C, the same on every CPU that runs the wheel.
Each step solves the 6x6 system (J Jᵀ + λI) y = e and moves q by Jᵀ y, the same update as
dm_control's (Jᵀ J + λI)⁻¹ Jᵀ e, and with λ = 0 the minimum-norm step its ``lstsq`` gives.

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
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_type_bench.sim import constants as C

__all__ = ["ArmIK", "IKSolution"]


#: Damped-least-squares settings: dm_control's ``qpos_from_site_pose`` defaults (its damping is
#: applied while the error norm exceeds the threshold; each step's norm is capped; the solve
#: stops when the error shrinks too little per step).
_REG_THRESHOLD = 0.1
_REG_STRENGTH = 3e-2
_MAX_UPDATE_NORM = 2.0
_PROGRESS_THRESH = 20.0
_TOL = 1e-10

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
        self._model = kinematic
        self._data = mujoco.MjData(kinematic)
        self._qadr = np.array([model.joint(j).qposadr[0] for j in C.ARM_JOINTS])
        dofs = np.array([model.joint(j).dofadr[0] for j in C.ARM_JOINTS])
        # a slice reads the same Jacobian columns as the index array, without its copy
        contiguous = bool(np.all(np.diff(dofs) == 1))
        self._dofs: slice | np.ndarray = (
            slice(int(dofs[0]), int(dofs[-1]) + 1) if contiguous else dofs
        )
        self._n_dofs = len(dofs)
        self._site = model.site(C.PALM_SITE).id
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
        in_palm = np.zeros(3)
        mujoco.mju_mulMatTVec3(in_palm, site.xmat, wrist - site.xpos)
        return shoulder, in_palm

    def out_of_reach(self, pos: np.ndarray, quat: np.ndarray) -> bool:
        """Whether no arm configuration can put the palm site at ``pos`` [m] with ``quat``: its
        wrist point would lie farther from the shoulder than the stretched arm (a necessary
        condition of reachability, exact up to the solver's position tolerance)."""
        unit = np.array(quat, dtype=np.float64)
        mujoco.mju_normalize4(unit)
        offset = np.zeros(3)
        mujoco.mju_rotVecQuat(offset, self._wrist_in_palm, unit)
        wrist = np.asarray(pos, dtype=np.float64) + offset
        return bool(mujoco.mju_norm3(wrist - self._shoulder) > ARM_REACH + self._pos_tol + 1e-3)

    def _errors(self, pos: np.ndarray, quat: np.ndarray) -> tuple[float, float]:
        site = self._data.site(self._site)
        perr = float(mujoco.mju_norm3(site.xpos - pos))
        cur = np.zeros(4)
        mujoco.mju_mat2Quat(cur, site.xmat)
        rerr = float(2.0 * np.arccos(min(1.0, abs(float(mujoco.mju_dot(cur, quat))))))
        return perr, rerr

    def _dls(self, pos: np.ndarray, quat: np.ndarray) -> bool:
        """Damped least squares from the current ``qpos`` of the solver's data to the palm
        target (in place); True when the error norm fell below the tolerance."""
        model, data, dofs = self._model, self._data, self._dofs
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        jac = np.zeros((6, self._n_dofs))
        err, site_quat, neg, err_quat = np.zeros(6), np.zeros(4), np.zeros(4), np.zeros(4)
        jjt, y, step = np.zeros((6, 6)), np.zeros(6), np.zeros(self._n_dofs)
        update = np.zeros(model.nv)
        site = data.site(self._site)
        # what mj_jacSite reads (frames, then subtree coms and dof axes): mj_fwdPosition's
        # inertia, factorisation and (disabled) collision stages are not needed
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        for _ in range(self._max_steps):
            err[:3] = pos - site.xpos
            mujoco.mju_mat2Quat(site_quat, site.xmat)
            mujoco.mju_negQuat(neg, site_quat)
            mujoco.mju_mulQuat(err_quat, quat, neg)
            mujoco.mju_quat2Vel(err[3:], err_quat, 1.0)
            err_norm = mujoco.mju_norm3(err[:3]) + mujoco.mju_norm3(err[3:])
            if err_norm < _TOL:
                return True
            mujoco.mj_jacSite(model, data, jacp, jacr, self._site)
            jac[:3], jac[3:] = jacp[:, dofs], jacr[:, dofs]
            mujoco.mju_mulMatMatT(jjt, jac, jac)
            if err_norm > _REG_THRESHOLD:
                jjt.flat[::7] += _REG_STRENGTH  # the diagonal
            if mujoco.mju_cholFactor(jjt, 1e-12) < 6:  # singular (no damping): minimal damping
                mujoco.mju_mulMatMatT(jjt, jac, jac)
                jjt.flat[::7] += 1e-9
                mujoco.mju_cholFactor(jjt, 0.0)
            mujoco.mju_cholSolve(y, jjt, err)
            mujoco.mju_mulMatTVec(step, jac, y)
            update_norm = mujoco.mju_norm(step)
            if update_norm == 0.0 or err_norm / update_norm > _PROGRESS_THRESH:
                return False
            if update_norm > _MAX_UPDATE_NORM:
                mujoco.mju_scl(step, step, _MAX_UPDATE_NORM / update_norm)
            update[dofs] = step
            mujoco.mj_integratePos(model, data.qpos, update, 1.0)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
        return False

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
        target_quat = target_quat.copy()
        mujoco.mju_normalize4(target_quat)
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
        data = self._data
        data.qpos[:] = 0.0
        data.qpos[self._qadr] = seed
        converged = self._dls(pos, quat)
        qpos = np.array(data.qpos[self._qadr])
        # wrap revolute angles into (-pi, pi] before the limit check (DLS may wind up)
        qpos = (qpos + np.pi) % (2 * np.pi) - np.pi
        data.qpos[self._qadr] = qpos
        mujoco.mj_kinematics(self._model, data)
        perr, rerr = self._errors(pos, quat)
        within = bool(np.all(qpos >= self._limits[:, 0]) and np.all(qpos <= self._limits[:, 1]))
        ok = bool(converged or (perr < self._pos_tol and rerr < self._rot_tol))
        ok = ok and within and perr < self._pos_tol and rerr < self._rot_tol
        return IKSolution(qpos=qpos, success=ok, position_error=perr, rotation_error=rerr)
