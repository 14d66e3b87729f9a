"""One full grasp trial in simulation: pre-grasp, approach, close, lift, hold, judge.

The trial runs the physics in chunks of one control period (``mj_step(m, d, nstep=k)`` with
``k = control_period / timestep``) between control updates, so Python does not run every physics
step (FINDINGS.md). The period is in seconds, so the controller's timing does not change with the
physics protocol's time step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.contacts import ContactReader, TypeRule, classify_grasp, link_class
from grasp_type_bench.sim.driver import ArmDriver, FloatingDriver, RobotDriver
from grasp_type_bench.sim.hand_control import CloseConfig, FingerCloser
from grasp_type_bench.sim.outcome import FailureReason, TrialOutcome
from grasp_type_bench.sim.poses import pose_to_matrix

__all__ = ["GraspExecutor", "TrialConfig"]


class SimUnstable(Exception):
    """Internal: the physics diverged during a trial."""


@dataclass(frozen=True)
class TrialConfig:
    """Timing and thresholds of a trial.

    Attributes:
        control_period: Time between control updates [s]; a whole number of physics time steps
            (:meth:`substeps`).
        backoff: Pre-grasp distance behind the grasp pose along the approach axis [m].
        approach_time: Duration of the straight-line approach [s].
        approach_waypoints: IK waypoints on the approach line.
        settle_time: Pause after the approach and after the lift for the arm to converge [s].
        stiffen_time: Time after the close with the stiffened targets, before the contact check
            and the lift [s].
        lift_height: Lift distance [m] (paper: 15 cm).
        lift_time: Duration of the lift [s].
        lift_waypoints: IK waypoints on the lift line.
        hold_time: Hold at the top before judging [s].
        success_rise: Rise over the rest height that counts as lifted [m] (paper code: 5 cm).
        in_hand_slip: Largest object motion relative to the palm for ``in_hand`` [m].
        close: Closing-controller parameters.
        type_rule: Executed-type thresholds.
    """

    control_period: float = 0.02
    backoff: float = 0.1
    approach_time: float = 0.5
    approach_waypoints: int = 5
    settle_time: float = 0.1
    stiffen_time: float = 0.2
    lift_height: float = 0.15
    lift_time: float = 0.6
    lift_waypoints: int = 5
    hold_time: float = 0.3
    success_rise: float = 0.05
    in_hand_slip: float = 0.03
    close: CloseConfig = field(default_factory=CloseConfig)
    type_rule: TypeRule = field(default_factory=TypeRule)

    def __post_init__(self) -> None:
        if self.approach_waypoints < 1 or self.lift_waypoints < 1:
            raise ConfigError(
                "TrialConfig.approach_waypoints and lift_waypoints must be >= 1, got "
                f"{self.approach_waypoints!r} and {self.lift_waypoints!r}"
            )
        for name in (
            "control_period",
            "backoff",
            "approach_time",
            "stiffen_time",
            "lift_height",
            "lift_time",
            "success_rise",
        ):
            if not getattr(self, name) > 0:
                raise ConfigError(f"TrialConfig.{name} must be > 0, got {getattr(self, name)!r}")

    def substeps(self, timestep: float) -> int:
        """Physics steps per control update at ``timestep`` [s].

        Raises:
            ConfigError: ``control_period`` is not a whole number (>= 1) of time steps.
        """
        steps = round(self.control_period / timestep)
        if steps < 1 or abs(steps * timestep - self.control_period) > 1e-9:
            raise ConfigError(
                f"TrialConfig.control_period {self.control_period!r} s is not a whole number of "
                f"physics time steps ({timestep!r} s); use a multiple of the time step"
            )
        return steps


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
        self._hand_q = np.array([model.joint(j).qposadr[0] for j in C.HAND_JOINTS])
        self._hand_v = np.array([model.joint(j).dofadr[0] for j in C.HAND_JOINTS])
        self._hand_act = np.array([model.actuator(a).id for a in C.HAND_ACTUATORS])
        self._limits = C.HAND_JOINT_LIMITS
        self._object = model.body(C.OBJECT_BODY).id
        self._table = model.body(C.TABLE_BODY).id
        self._palm_site = model.site(C.PALM_SITE).id
        robot = [model.body(n).id for n in (*C.HAND_BODIES, C.HAND_ROOT_BODY)]
        self._hand_bodies = frozenset(robot)
        self._arm_bodies = frozenset(model.body(n).id for n in C.ARM_BODIES) if arm else frozenset()
        self._robot_bodies = frozenset(robot) | self._arm_bodies
        self._scratch: mujoco.MjData | None = None  # for testing arm configurations, on demand
        self._substeps = self.config.substeps(model.opt.timestep)
        self._dt = model.opt.timestep * self._substeps
        self._steps = 0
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
        bad = data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
        if bad > 0 or not np.isfinite(data.qpos).all():
            raise SimUnstable("physics diverged (bad qacc / non-finite state)")
        if self.observer is not None:
            self.observer(data, self._phase)

    def _enter(self, data: mujoco.MjData, phase: str) -> None:
        """Start a trial phase (tells the observer, if any, at the pre-grasp)."""
        self._phase = phase
        if phase == "pre_grasp" and self.observer is not None:
            self.observer(data, phase)

    def _robot_touches_world(
        self, data: mujoco.MjData, bodies: frozenset[int] | None = None
    ) -> str | None:
        """``"robot_body/other_body"`` of a contact of ``bodies`` (default: the robot's) with the
        object or table, else None."""
        mine = self._robot_bodies if bodies is None else bodies
        body_of = self.model.geom_bodyid
        for i in range(data.ncon):
            b1 = int(body_of[data.contact[i].geom1])
            b2 = int(body_of[data.contact[i].geom2])
            for a, b in ((b1, b2), (b2, b1)):
                if a in mine and (b == self._object or b == self._table):
                    return f"{self.model.body(a).name}/{self.model.body(b).name}"
        return None

    def _collision_free(
        self, data: mujoco.MjData, hand: np.ndarray
    ) -> Callable[[np.ndarray], bool]:
        """A test of arm configurations at the pre-grasp: robot clear of table and object (in a
        scratch copy of ``data``, which is not touched)."""
        if self._scratch is None:
            self._scratch = mujoco.MjData(self.model)
        scratch = self._scratch

        def free(arm_target: np.ndarray) -> bool:
            mujoco.mj_copyData(scratch, self.model, data)
            self.driver.teleport(scratch, arm_target)
            self.set_hand(scratch, hand, teleport=True)
            mujoco.mj_forward(self.model, scratch)
            return self._robot_touches_world(scratch) is None

        return free

    def _object_table_contact(self, data: mujoco.MjData) -> bool:
        body_of = self.model.geom_bodyid
        for i in range(data.ncon):
            pair = {int(body_of[data.contact[i].geom1]), int(body_of[data.contact[i].geom2])}
            if pair == {self._object, self._table}:
                return True
        return False

    def _object_in_palm(self, data: mujoco.MjData) -> np.ndarray:
        rot = data.site_xmat[self._palm_site].reshape(3, 3)
        return np.asarray(rot.T @ (data.xpos[self._object] - data.site_xpos[self._palm_site]))

    def _move(self, data: mujoco.MjData, targets: list[np.ndarray], duration: float) -> None:
        """Follow targets (first = current) in equal time slices, then settle."""
        segments = len(targets) - 1
        n = max(1, round(duration / self._dt / max(segments, 1)))
        for s in range(segments):
            for k in range(1, n + 1):
                self.driver.command(data, targets[s], targets[s + 1], k / n)
                self._chunk(data)
        for _ in range(max(1, round(self.config.settle_time / self._dt))):
            self._chunk(data)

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
        rest_z = float(data.xpos[self._object][2])
        try:
            return self._execute(data, grasp_type, np.asarray(palm_pose), preshape, rest_z)
        except SimUnstable as exc:
            return TrialOutcome(
                planned_type=planned,
                executed_type="none",
                lift_success=False,
                in_hand=False,
                failure_reason=FailureReason.SIM_UNSTABLE.value,
                sim_time=self._steps * self.model.opt.timestep,
                steps=self._steps,
                detail={"error": str(exc)},
            )

    def _fail(self, planned: str, reason: FailureReason, **detail: object) -> TrialOutcome:
        return TrialOutcome(
            planned_type=planned,
            executed_type="none",
            lift_success=False,
            in_hand=False,
            failure_reason=reason.value,
            sim_time=self._steps * self.model.opt.timestep,
            steps=self._steps,
            detail=dict(detail),
        )

    def _waypoints(self, start: np.ndarray, end_pos: np.ndarray, n: int) -> list[np.ndarray]:
        return [
            np.concatenate([start[:3] + (end_pos - start[:3]) * (k / n), start[3:7]])
            for k in range(n + 1)
        ]

    def _execute(
        self,
        data: mujoco.MjData,
        grasp_type: GraspType,
        palm_pose: np.ndarray,
        preshape: np.ndarray,
        rest_z: float,
    ) -> TrialOutcome:
        cfg = self.config
        planned = grasp_type.label
        approach_axis = pose_to_matrix(palm_pose)[:3, 0]  # palm +x points at the object
        pre = np.concatenate([palm_pose[:3] - cfg.backoff * approach_axis, palm_pose[3:7]])
        approach = self._waypoints(pre, palm_pose[:3], cfg.approach_waypoints)
        lift_end = palm_pose[:3] + np.array([0.0, 0.0, cfg.lift_height])
        lift = self._waypoints(palm_pose, lift_end, cfg.lift_waypoints)
        targets = self.driver.plan([*approach, *lift[1:]])
        if targets is None:
            return self._fail(planned, FailureReason.UNREACHABLE)
        app_targets, lift_targets = targets[: len(approach)], targets[len(approach) - 1 :]

        # 1. pre-grasp: placed as a collision-free motion planner would leave it
        hand = self.hand_targets(preshape)
        self.driver.teleport(data, app_targets[0])
        self.set_hand(data, hand, teleport=True)
        mujoco.mj_forward(self.model, data)
        hit = self._robot_touches_world(data)
        if hit and self._arm_bodies and not self._robot_touches_world(data, self._hand_bodies):
            # Only the arm is in the way: choose another arm configuration for the same palm
            # path, as a collision-free motion planner would (the IK restarts, in order).
            others = self.driver.plan(
                [*approach, *lift[1:]], accept=self._collision_free(data, hand)
            )
            if others is not None:
                app_targets, lift_targets = others[: len(approach)], others[len(approach) - 1 :]
                self.driver.teleport(data, app_targets[0])
                self.set_hand(data, hand, teleport=True)
                mujoco.mj_forward(self.model, data)
                hit = self._robot_touches_world(data)
        if hit:
            return self._fail(
                planned, FailureReason.APPROACH_COLLISION, phase="pre_grasp", contact=hit
            )

        self._enter(data, "pre_grasp")

        # 2. straight-line approach; any robot contact with table or object fails the trial
        self._enter(data, "approach")
        segments = len(app_targets) - 1
        n = max(1, round(cfg.approach_time / self._dt / segments))
        for s in range(segments):
            for k in range(1, n + 1):
                self.driver.command(data, app_targets[s], app_targets[s + 1], k / n)
                self._chunk(data)
                hit = self._robot_touches_world(data)
                if hit:
                    return self._fail(
                        planned, FailureReason.APPROACH_COLLISION, phase="approach", contact=hit
                    )
        for _ in range(max(1, round(cfg.settle_time / self._dt))):
            self._chunk(data)
            hit = self._robot_touches_world(data)
            if hit:
                return self._fail(
                    planned, FailureReason.APPROACH_COLLISION, phase="approach", contact=hit
                )

        # 3. close with the type's controller, then stiffen
        self._enter(data, "close")
        closer = FingerCloser(grasp_type, hand, self._limits, cfg.close, self._dt)
        for _ in range(max(1, round(cfg.close.timeout / self._dt))):
            targets16 = closer.update(data.qpos[self._hand_q], data.qvel[self._hand_v])
            data.ctrl[self._hand_act] = targets16
            self._chunk(data)
            if closer.done:
                break
        data.ctrl[self._hand_act] = closer.stiffen(data.qpos[self._hand_q])
        for _ in range(max(1, round(cfg.stiffen_time / self._dt))):
            self._chunk(data)
        if not self._contacts.hand_object(data):
            return self._fail(planned, FailureReason.NO_CONTACT)
        in_palm_closed = self._object_in_palm(data)

        # 4. lift and hold
        self._enter(data, "lift")
        self._move(data, lift_targets, cfg.lift_time)
        self._enter(data, "hold")
        for _ in range(max(1, round(cfg.hold_time / self._dt))):
            self._chunk(data)

        # 5. judge
        return self._judge(data, planned, rest_z, in_palm_closed)

    def _judge(
        self, data: mujoco.MjData, planned: str, rest_z: float, in_palm_closed: np.ndarray
    ) -> TrialOutcome:
        cfg = self.config
        contacts = self._contacts.hand_object(data)
        per_link: dict[str, float] = {}
        for name, force in contacts:
            per_link[name] = per_link.get(name, 0.0) + force
        executed = classify_grasp(((link_class(n), f) for n, f in contacts), cfg.type_rule).value
        rise = float(data.xpos[self._object][2]) - rest_z
        lifted = rise >= cfg.success_rise and not self._object_table_contact(data)
        slip = float(np.linalg.norm(self._object_in_palm(data) - in_palm_closed))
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
        )
