"""One full grasp trial in simulation: pre-grasp, approach, close, lift, hold, judge.

The trial runs the physics in chunks of one control period (``mj_step(m, d, nstep=k)`` with
``k = control_period / timestep``) between control updates, so Python does not run every physics
step (docs/performance.md). The period is in seconds, so the controller's timing does not change
with the physics protocol's time step.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from grasp_type_bench._linalg import norm
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.collisions import RobotContact, RobotWorldContacts
from grasp_type_bench.sim.contacts import ContactReader, classify_grasp, link_class
from grasp_type_bench.sim.driver import ArmDriver, FloatingDriver, RobotDriver
from grasp_type_bench.sim.hand_control import FingerCloser
from grasp_type_bench.sim.motion import path_point, profile
from grasp_type_bench.sim.outcome import FailureReason, TrialOutcome
from grasp_type_bench.sim.pinch import PinchCloser
from grasp_type_bench.sim.poses import pose_to_matrix
from grasp_type_bench.sim.trial_config import TrialConfig

__all__ = ["GraspExecutor", "TrialConfig", "diverged"]


class SimUnstable(Exception):
    """Internal: the physics diverged during a trial."""


#: MuJoCo's warnings of a diverged simulation (each resets the data).
_DIVERGED = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def diverged(data: mujoco.MjData) -> bool:
    """Whether the physics diverged: MuJoCo warned of a bad qpos, qvel or qacc since the last
    ``mj_resetData`` (it then resets the data itself, so the state alone does not show it), or
    ``qpos`` is non-finite."""
    bad = sum(data.warning[w].number for w in _DIVERGED)
    return bool(bad > 0 or not np.isfinite(data.qpos).all())


class GraspExecutor:
    """Runs grasp trials on one compiled scene (arm or floating variant, with an object).

    Args:
        model: The scene, compiled once per object.
        arm: Whether the model is the arm variant.
        config: Trial timing and thresholds.
    """

    def __init__(self, model: mujoco.MjModel, arm: bool, config: TrialConfig | None = None) -> None:
        self.model = model
        self.config = config or TrialConfig()
        self.driver: RobotDriver = ArmDriver(model) if arm else FloatingDriver(model)
        self._contacts = ContactReader(model)
        self._world = RobotWorldContacts(model, arm)
        self._hand_q = np.array([model.joint(j).qposadr[0] for j in C.HAND_JOINTS])
        self._hand_v = np.array([model.joint(j).dofadr[0] for j in C.HAND_JOINTS])
        self._hand_act = np.array([model.actuator(a).id for a in C.HAND_ACTUATORS])
        self._limits = C.HAND_JOINT_LIMITS
        self._object = model.body(C.OBJECT_BODY).id
        self._table = model.body(C.TABLE_BODY).id
        self._palm_site = model.site(C.PALM_SITE).id
        self._arm = bool(arm)
        self._scratch: mujoco.MjData | None = None  # for testing arm configurations, on demand
        self._substeps = self.config.substeps(model.opt.timestep)
        self._dt = model.opt.timestep * self._substeps
        self._steps = 0
        self._rest_z = 0.0
        #: Called as ``observer(data, phase)`` after the pre-grasp placement and after every
        #: control period of a trial when set (``phase``: ``"pre_grasp"``, ``"approach"``,
        #: ``"close"``, ``"lift"``, ``"hold"``), e.g. to record frames. It must not change
        #: ``data``. None (default): no calls.
        self.observer: Callable[[mujoco.MjData, str], None] | None = None
        self._phase = "pre_grasp"

    # ---------------------------------------------------------------- helpers
    def hand_targets(self, preshape: np.ndarray) -> np.ndarray:
        """(16,) hand joint targets of a preshape: planned joints 0/1, every other joint at 0."""
        targets = np.zeros(16)
        targets[list(C.PRESHAPE_INDICES)] = preshape
        return np.clip(targets, self._limits[:, 0], self._limits[:, 1])

    def set_hand(self, data: mujoco.MjData, targets: np.ndarray, teleport: bool = False) -> None:
        """Command (and optionally place, at rest) the hand joints."""
        data.ctrl[self._hand_act] = targets
        if teleport:
            data.qpos[self._hand_q] = targets
            data.qvel[self._hand_v] = 0.0

    def _chunk(self, data: mujoco.MjData) -> None:
        mujoco.mj_step(self.model, data, nstep=self._substeps)
        self._steps += self._substeps
        # MuJoCo resets the data when it meets a bad qpos, qvel or qacc: the trial would go on
        # from the model's default state, so any of the three ends it
        if diverged(data):
            raise SimUnstable("physics diverged (bad qpos / qvel / qacc, non-finite state)")
        if self.observer is not None:
            self.observer(data, self._phase)

    def _enter(self, data: mujoco.MjData, phase: str) -> None:
        """Start a trial phase (tells the observer, if any, at the pre-grasp)."""
        self._phase = phase
        if phase == "pre_grasp" and self.observer is not None:
            self.observer(data, phase)

    def approach_violation(
        self, data: mujoco.MjData, remaining: float, placed: bool = False
    ) -> RobotContact | None:
        """The contact that fails the approach with ``remaining`` [m] of it left, or None.

        Arm contact with the table or the object always fails; palm-table contact deeper than
        ``table_penetration_max``, and finger-table contact deeper than
        ``digit_table_penetration_max`` (None: any: the fingers' servos yield to the table);
        hand-object contact with more than ``grazing_distance`` of the approach left (closer,
        touching the object is part of grasping it).

        Args:
            data: The scene's data after a forward pass.
            remaining: Approach distance still ahead [m].
            placed: The robot was placed there, not moved (the pre-grasp): a finger in the
                table has not yielded, so ``table_penetration_max`` holds for it too.
        """
        cfg = self.config
        digit_max = cfg.table_penetration_max if placed else cfg.digit_table_penetration_max
        for c in self._world.scan(data):
            if c.part == "arm":
                return c
            if c.other == "table":
                limit = digit_max if c.digit else cfg.table_penetration_max
                if limit is not None and c.depth > limit:
                    return c
            if c.other == "object" and remaining > cfg.grazing_distance + 1e-9:
                return c
        return None

    def place(
        self,
        data: mujoco.MjData,
        arm_target: np.ndarray,
        hand: np.ndarray,
        static: bool = False,
        collide: bool = True,
    ) -> None:
        """The robot at rest at a configuration, with the hand in its preshape: a forward pass,
        or with ``static`` only kinematics and collision detection (what contact checks read;
        several times cheaper), and with ``collide=False`` kinematics alone (what distance
        queries read)."""
        self.driver.teleport(data, arm_target)
        self.set_hand(data, hand, teleport=True)
        if static:
            mujoco.mj_kinematics(self.model, data)
            if collide:
                mujoco.mj_collision(self.model, data)
        else:
            mujoco.mj_forward(self.model, data)

    def _collision_free(
        self, data: mujoco.MjData, hand: np.ndarray
    ) -> Callable[[np.ndarray], bool]:
        """A test of arm configurations at the pre-grasp: no contact that fails the approach (in
        a scratch copy of ``data``, which is not touched)."""
        if self._scratch is None:
            self._scratch = mujoco.MjData(self.model)
        scratch = self._scratch

        def free(arm_target: np.ndarray) -> bool:
            mujoco.mj_copyData(scratch, self.model, data)
            self.place(scratch, arm_target, hand, static=True)
            return self.approach_violation(scratch, self.config.backoff, placed=True) is None

        return free

    def _object_table_contact(self, data: mujoco.MjData) -> bool:
        body_of = self.model.geom_bodyid
        for i in range(data.ncon):
            pair = {int(body_of[data.contact[i].geom1]), int(body_of[data.contact[i].geom2])}
            if pair == {self._object, self._table}:
                return True
        return False

    def object_in_palm(self, data: mujoco.MjData) -> np.ndarray:
        """(3,) the object's origin in the palm frame (site ``hand/palm_grasp``) [m]."""
        out = np.zeros(3)
        mujoco.mju_mulMatTVec3(
            out,
            data.site_xmat[self._palm_site],
            data.xpos[self._object] - data.site_xpos[self._palm_site],
        )
        return out

    def _follow(
        self,
        data: mujoco.MjData,
        targets: list[np.ndarray],
        duration: float,
        check: Callable[[mujoco.MjData, float], RobotContact | None] | None = None,
    ) -> RobotContact | None:
        """Follow the targets (first = current) with the time profile, then settle.

        ``check(data, remaining_share)`` runs after every control period (``remaining_share``:
        the share of the path still ahead, 0 while settling); its first non-None answer stops the
        motion and is returned.
        """
        cfg = self.config
        n = max(1, round(duration / self._dt))
        for k in range(1, n + 1):
            s = profile(cfg.motion_profile, k / n)
            seg, frac = path_point(len(targets), s)
            self.driver.command(data, targets[seg], targets[seg + 1], frac)
            self._chunk(data)
            if check is not None and (hit := check(data, 1.0 - s)) is not None:
                return hit
        for _ in range(max(1, round(cfg.settle_time / self._dt))):
            self._chunk(data)
            if check is not None and (hit := check(data, 0.0)) is not None:
                return hit
        return None

    def _waypoints(self, start: np.ndarray, end_pos: np.ndarray, n: int) -> list[np.ndarray]:
        return [
            np.concatenate([start[:3] + (end_pos - start[:3]) * (k / n), start[3:7]])
            for k in range(n + 1)
        ]

    # ---------------------------------------------------------------- trial
    def execute(
        self,
        data: mujoco.MjData,
        grasp_type: GraspType,
        palm_pose: np.ndarray,
        preshape: np.ndarray,
    ) -> TrialOutcome:
        """Run one trial from the current (settled) state. Never raises for physics failures."""
        self._steps = 0
        self._phase = "pre_grasp"
        planned = grasp_type.label
        self._rest_z = float(data.xpos[self._object][2])
        if not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
            return self._fail(
                data, planned, FailureReason.SIM_UNSTABLE, error="non-finite start state"
            )
        try:
            return self._execute(data, grasp_type, np.asarray(palm_pose), preshape)
        except SimUnstable as exc:
            return self._fail(data, planned, FailureReason.SIM_UNSTABLE, error=str(exc))

    def _close(self, data: mujoco.MjData, grasp_type: GraspType, hand: np.ndarray) -> None:
        """Close with the type's controller until every finger stopped (or the timeout), then
        set the stiffened targets."""
        cfg = self.config.close
        steps = max(1, round(cfg.timeout / self._dt))
        if grasp_type == GraspType.PRECISION and cfg.precision_mode == "pinch":
            pinch = PinchCloser(self.model, data, hand, self._limits, cfg, self._dt)
            for _ in range(steps):
                data.ctrl[self._hand_act] = pinch.update(data)
                self._chunk(data)
                if pinch.done:
                    break
            data.ctrl[self._hand_act] = pinch.stiffen(data)
            return
        closer = FingerCloser(grasp_type, hand, self._limits, cfg, self._dt)
        for _ in range(steps):
            data.ctrl[self._hand_act] = closer.update(
                data.qpos[self._hand_q], data.qvel[self._hand_v]
            )
            self._chunk(data)
            if closer.done:
                break
        data.ctrl[self._hand_act] = closer.stiffen(data.qpos[self._hand_q])

    def _rise(self, data: mujoco.MjData) -> float:
        return float(data.xpos[self._object][2]) - self._rest_z

    def _fail(
        self, data: mujoco.MjData, planned: str, reason: FailureReason, **detail: object
    ) -> TrialOutcome:
        rise = self._rise(data)
        return TrialOutcome(
            planned_type=planned,
            executed_type="none",
            lift_success=False,
            in_hand=False,
            failure_reason=reason.value,
            object_rise=rise if np.isfinite(rise) else 0.0,
            sim_time=self._steps * self.model.opt.timestep,
            steps=self._steps,
            detail=dict(detail),
        )

    def palm_path(self, palm_pose: np.ndarray) -> list[np.ndarray]:
        """The palm poses (7-vectors) a trial moves through: the pre-grasp, ``backoff`` behind
        the grasp along the approach axis (palm +x), the approach waypoints to the grasp pose
        (``approach_waypoints + 1`` poses in all), then the lift waypoints."""
        cfg = self.config
        palm_pose = np.asarray(palm_pose, dtype=np.float64)
        approach_axis = pose_to_matrix(palm_pose)[:3, 0]  # palm +x points at the object
        pre = np.concatenate([palm_pose[:3] - cfg.backoff * approach_axis, palm_pose[3:7]])
        approach = self._waypoints(pre, palm_pose[:3], cfg.approach_waypoints)
        lift_end = palm_pose[:3] + np.array([0.0, 0.0, cfg.lift_height])
        lift = self._waypoints(palm_pose, lift_end, cfg.lift_waypoints)
        return [*approach, *lift[1:]]

    def place_pregrasp(
        self,
        data: mujoco.MjData,
        path: list[np.ndarray],
        targets: list[np.ndarray],
        hand: np.ndarray,
        static: bool = False,
    ) -> tuple[list[np.ndarray], RobotContact | None]:
        """Place the robot at the pre-grasp as a collision-free motion planner would leave it;
        returns the (possibly re-chosen) arm targets and the contact that blocks it, if any.

        Args:
            data: The scene's data (changed: the robot is placed).
            path: :meth:`palm_path` of the grasp.
            targets: The driver's targets of ``path``.
            hand: (16,) hand joint targets of the preshape (:meth:`hand_targets`).
            static: As for :meth:`place` (a static check, not the trial).
        """
        self.place(data, targets[0], hand, static)
        hit = self.approach_violation(data, self.config.backoff, placed=True)
        if hit is not None and hit.part == "arm":
            # Only the arm is in the way: choose another arm configuration for the same palm
            # path, as a collision-free motion planner would (the IK restarts, in order).
            others = self.driver.plan(path, accept=self._collision_free(data, hand))
            if others is not None:
                targets = others
                self.place(data, targets[0], hand, static)
                hit = self.approach_violation(data, self.config.backoff, placed=True)
        return targets, hit

    def _execute(
        self,
        data: mujoco.MjData,
        grasp_type: GraspType,
        palm_pose: np.ndarray,
        preshape: np.ndarray,
    ) -> TrialOutcome:
        cfg = self.config
        planned = grasp_type.label
        path = self.palm_path(palm_pose)
        targets = self.driver.plan(path)
        if targets is None:
            return self._fail(data, planned, FailureReason.UNREACHABLE)

        # 1. pre-grasp: placed as a collision-free motion planner would leave it
        hand = self.hand_targets(preshape)
        targets, hit = self.place_pregrasp(data, path, targets, hand)
        if hit is not None:
            return self._fail(
                data, planned, FailureReason.PREGRASP_COLLISION, contact=hit.describe()
            )
        n_app = cfg.approach_waypoints + 1
        app_targets, lift_targets = targets[:n_app], targets[n_app - 1 :]
        self._enter(data, "pre_grasp")

        # 2. approach with the time profile; contact that fails it: approach_violation
        self._enter(data, "approach")
        hit = self._follow(
            data,
            app_targets,
            cfg.approach_time,
            check=lambda d, share: self.approach_violation(d, share * cfg.backoff),
        )
        if hit is not None:
            return self._fail(
                data, planned, FailureReason.APPROACH_COLLISION, contact=hit.describe()
            )

        # 3. close with the type's controller, then stiffen
        self._enter(data, "close")
        self._close(data, grasp_type, hand)
        for _ in range(max(1, round(cfg.stiffen_time / self._dt))):
            self._chunk(data)
        if not self._contacts.hand_object(data):
            return self._fail(data, planned, FailureReason.NO_CONTACT)
        in_palm_closed = self.object_in_palm(data)

        # 4. lift and hold; the object must stay in contact with the hand through the hold
        self._enter(data, "lift")
        self._follow(data, lift_targets, cfg.lift_time)
        self._enter(data, "hold")
        held = self.hold(data)

        # 5. judge
        return self.judge(data, planned, self._rest_z, in_palm_closed, held)

    def hold(self, data: mujoco.MjData) -> bool:
        """Hold for ``hold_time`` with the current targets; whether the object touched the hand
        at every control period (the held-lift rule of :meth:`judge`)."""
        held = True
        for _ in range(max(1, round(self.config.hold_time / self._dt))):
            self._chunk(data)
            held = held and bool(self._contacts.hand_object(data))
        return held

    def judge(
        self,
        data: mujoco.MjData,
        planned: str,
        rest_z: float,
        in_palm_closed: np.ndarray,
        held: bool,
    ) -> TrialOutcome:
        """The trial's verdict on the state at the end of the hold (docs/env.md, "Success").

        Args:
            data: The scene's data at the end of the hold (contacts of its last step).
            planned: The type the action asked for (``"precision"`` / ``"power"``).
            rest_z: Height of the object's origin at rest, before the trial [m].
            in_palm_closed: (3,) :meth:`object_in_palm` when the fingers had closed [m].
            held: The object touched the hand at every control period of the hold.
        """
        cfg = self.config
        contacts = self._contacts.hand_object(data)
        per_link: dict[str, float] = {}
        for name, force in contacts:
            per_link[name] = per_link.get(name, 0.0) + force
        executed = classify_grasp(((link_class(n), f) for n, f in contacts), cfg.type_rule).value
        rise = float(data.xpos[self._object][2]) - rest_z
        # lifted: high enough, off the table, and held by the hand through the hold (an object
        # falling past the hand is not lifted)
        lifted = rise >= cfg.success_rise and held and not self._object_table_contact(data)
        slip = norm(self.object_in_palm(data) - in_palm_closed)
        in_hand = bool(contacts) and slip < cfg.in_hand_slip
        if not lifted:
            reason = FailureReason.LIFT_FAILED
        elif executed != planned:
            reason = FailureReason.WRONG_TYPE
        else:
            reason = FailureReason.NONE
        return TrialOutcome(
            planned_type=planned,
            executed_type=executed,
            lift_success=lifted,
            in_hand=in_hand,
            failure_reason=reason.value,
            contacts=per_link,
            object_displacement_in_palm=slip,
            object_rise=rise,
            sim_time=self._steps * self.model.opt.timestep,
            steps=self._steps,
            detail={} if held else {"held": False},
        )
