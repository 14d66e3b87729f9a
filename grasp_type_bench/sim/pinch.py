"""The fingertip-pinch precision controller: the thumb tip and the finger tips close on a common
point through the hand's own kinematics.

The paper's precision controller (:class:`~grasp_type_bench.sim.hand_control.FingerCloser` with
``precision_mode="joint"``) closes joints 1-2 of the fingers and 14-15 of the thumb at constant
joint speeds. Measured with the oracle, its fingertips sweep down and press the object into the
table, and the thumb does not meet them (``docs/physics.md``). This controller closes the same
joints, but in fingertip space, as a pinch does:

1. At the start of the close, the pinch point ``P`` is set midway between the thumb tip and the
   mean of the pinching finger tips (index, middle, ring by default).
2. Every control period each tip's target moves toward ``P`` along the line from its start, at
   ``pinch_speed``, at most ``pinch_lead`` ahead of the tip; the closing joints follow it by one
   damped least-squares step on the tip's Jacobian (MuJoCo's ``mj_jacSite``), each joint target
   at most ``max_lead`` ahead of its joint. The finger base joints (0, 4, 8) and thumb 12, 13
   keep the planner's values; the distal finger joints stay open, as in the paper.
3. A tip stops when it stalls against the object (slower than ``pinch_stall_speed`` with its
   target pinned ahead) or passes ``P`` by ``pinch_overshoot``; a stopped tip keeps pushing.
4. Stiffening sets each tip's target ``pinch_squeeze`` past its contact along its closing line
   (each joint target at most ``pinch_grip`` ahead, so the servos push at their force
   limit): opposed tips squeeze the object between them (internal forces), not into the table.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.hand_control import CloseConfig

__all__ = ["PINCH_JOINTS", "PinchCloser", "fingertips_in_palm", "pinch_point_in_palm"]

#: Closing joints (Allegro indices) of each pinching digit: the paper's precision joints.
PINCH_JOINTS: dict[str, tuple[int, int]] = {
    "index": (1, 2),
    "middle": (5, 6),
    "ring": (9, 10),
    "thumb": (14, 15),
}
#: Damping of the least-squares step [m].
_DLS_DAMPING = 0.01


@functools.cache
def _hand_kinematics() -> tuple[mujoco.MjModel, mujoco.MjData]:
    from grasp_type_bench.sim.scene import build_model

    model = build_model(arm=False)
    return model, mujoco.MjData(model)


@functools.cache
def _kinematics_indices() -> tuple[np.ndarray, int, dict[str, int]]:
    """The preshape joints' qpos addresses, the palm site's id and the tip sites' ids."""
    model, _ = _hand_kinematics()
    adr = np.array([model.joint(C.HAND_JOINTS[j]).qposadr[0] for j in C.PRESHAPE_INDICES])
    tips = {f: model.site(f"{C.HAND_PREFIX}{f}_tip").id for f in C.FINGERS}
    return adr, model.site(C.PALM_SITE).id, tips


def fingertips_in_palm(preshape: np.ndarray) -> dict[str, np.ndarray]:
    """Fingertip positions (tip sphere centres) in the palm frame (the palm site's) [m], for a
    preshape (8,) [rad] with every other joint at 0, as the hand stands at the pre-grasp."""
    model, data = _hand_kinematics()
    adr, palm, tips = _kinematics_indices()
    joints = np.asarray(preshape, dtype=np.float64)
    if joints.shape != adr.shape:  # an assignment would broadcast a wrong length
        raise ValueError(f"preshape must have shape {adr.shape}, got {joints.shape}")
    data.qpos[:] = model.qpos0
    data.qpos[adr] = joints
    mujoco.mj_kinematics(model, data)
    origin = data.site_xpos[palm]
    xmat = data.site_xmat[palm]
    out = {}
    for f in C.FINGERS:
        out[f] = np.zeros(3)
        mujoco.mju_mulMatTVec3(out[f], xmat, data.site_xpos[tips[f]] - origin)
    return out


def pinch_point_in_palm(
    preshape: np.ndarray, fingers: tuple[str, ...] = ("index", "middle", "ring")
) -> np.ndarray:
    """(3,) the pinch point of a preshape in the palm frame [m]: midway between the thumb tip
    and the mean of ``fingers``' tips, where :class:`PinchCloser` closes them. A planner puts the
    object's centre here to pinch it."""
    tips = fingertips_in_palm(preshape)
    return np.asarray(0.5 * (tips["thumb"] + np.mean([tips[f] for f in fingers], axis=0)))


class PinchCloser:
    """State machine of one fingertip pinch (module docstring).

    Args:
        model: The compiled scene.
        data: Its data at the start of the close (after the approach).
        start_targets: (16,) servo targets at the start of the close [rad].
        limits: (16, 2) joint limits [rad].
        config: Controller parameters (the ``pinch_*`` fields and ``max_lead``).
        dt: Control period [s].
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        start_targets: np.ndarray,
        limits: np.ndarray,
        config: CloseConfig,
        dt: float,
    ) -> None:
        self._model = model
        self._config = config
        self._dt = dt
        self._limits = limits
        self._targets = np.array(start_targets, dtype=np.float64)
        digits: tuple[str, ...] = ("thumb", *config.pinch_fingers)
        self._digits = digits
        self._site = [model.site(f"{C.HAND_PREFIX}{d}_tip").id for d in digits]
        joints = [PINCH_JOINTS[d] for d in digits]
        self._q = [
            np.array([model.joint(C.HAND_JOINTS[j]).qposadr[0] for j in js]) for js in joints
        ]
        self._dof = [
            np.array([model.joint(C.HAND_JOINTS[j]).dofadr[0] for j in js]) for js in joints
        ]
        self._joints = [np.array(js) for js in joints]
        tips = np.array([data.site_xpos[s] for s in self._site])
        self.pinch_point = 0.5 * (tips[0] + tips[1:].mean(axis=0))
        gap = self.pinch_point - tips
        self._length = np.linalg.norm(gap, axis=1)
        self._dir = gap / np.maximum(self._length, 1e-9)[:, None]
        self._start = tips
        self._travel = np.zeros(len(digits))  # how far each target has moved along its line [m]
        self._stopped = np.zeros(len(digits), dtype=bool)
        self._stall = np.zeros(len(digits), dtype=int)
        self._last = tips.copy()
        self._jac = np.zeros((3, model.nv))

    @property
    def done(self) -> bool:
        """Every pinching tip has stopped."""
        return bool(self._stopped.all())

    @property
    def digits(self) -> tuple[str, ...]:
        """The pinching digits: the thumb, then ``pinch_fingers``."""
        return self._digits

    @property
    def stopped(self) -> tuple[bool, ...]:
        """Whether each digit of :attr:`digits` has stopped."""
        return tuple(bool(x) for x in self._stopped)

    @property
    def targets(self) -> np.ndarray:
        """(16,) current servo targets [rad]."""
        return self._targets

    def _step_joints(
        self, data: mujoco.MjData, k: int, goal: np.ndarray, lead: float | None = None
    ) -> None:
        """One damped least-squares step of digit ``k``'s closing joints toward ``goal``, each
        joint's target at most ``lead`` (default ``max_lead``) from the joint [rad]."""
        mujoco.mj_jacSite(self._model, data, self._jac, None, self._site[k])
        jac = self._jac[:, self._dof[k]]
        err = goal - data.site_xpos[self._site[k]]
        # (JᵀJ + d²I) step = Jᵀ err with MuJoCo's linear algebra (not numpy's BLAS/LAPACK,
        # whose result depends on the CPU's kernel; docs/performance.md, "BLAS kernels")
        n = jac.shape[1]
        normal, rhs, step = np.zeros((n, n)), np.zeros(n), np.zeros(n)
        mujoco.mju_mulMatTMat(normal, jac, jac)
        normal[np.diag_indices(n)] += _DLS_DAMPING**2
        mujoco.mju_mulMatTVec(rhs, jac, err)
        mujoco.mju_cholFactor(normal, 0.0)
        mujoco.mju_cholSolve(step, normal, rhs)
        q = data.qpos[self._q[k]]
        lead = self._config.max_lead if lead is None else lead
        step = np.clip(step, -lead, lead)
        joints = self._joints[k]
        self._targets[joints] = np.clip(q + step, self._limits[joints, 0], self._limits[joints, 1])

    def update(self, data: mujoco.MjData) -> np.ndarray:
        """Advance one control step; returns the (16,) servo targets [rad]."""
        cfg = self._config
        tips = np.array([data.site_xpos[s] for s in self._site])
        speed = np.linalg.norm(tips - self._last, axis=1) / self._dt
        self._last = tips
        done_len = self._length + cfg.pinch_overshoot
        for k in range(len(self._digits)):
            if self._stopped[k]:
                continue
            # progress of the tip along its closing line, and the target ahead of it
            along = float(mujoco.mju_dot3(tips[k] - self._start[k], self._dir[k]))
            self._travel[k] = min(
                self._travel[k] + cfg.pinch_speed * self._dt, along + cfg.pinch_lead, done_len[k]
            )
            goal = self._start[k] + self._travel[k] * self._dir[k]
            self._step_joints(data, k, goal)
            pinned = self._travel[k] - along >= cfg.pinch_lead - 1e-4
            stalled = speed[k] < cfg.pinch_stall_speed and pinned
            self._stall[k] = self._stall[k] + 1 if stalled else 0
            if self._stall[k] >= cfg.stall_steps or along >= done_len[k] - 1e-4:
                self._stopped[k] = True
        return self._targets

    def stiffen(self, data: mujoco.MjData) -> np.ndarray:
        """Targets ``pinch_squeeze`` past each tip along its closing line (the grip)."""
        tips = np.array([data.site_xpos[s] for s in self._site])
        cfg = self._config
        for k in range(len(self._digits)):
            self._step_joints(data, k, tips[k] + cfg.pinch_squeeze * self._dir[k], cfg.pinch_grip)
        return self._targets
