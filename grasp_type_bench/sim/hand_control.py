"""The type-specific closing controllers (paper Sec. IV-A, docs/method.md §5).

* Power closes joints 1, 2, 3 of each non-thumb finger and thumb joints 14, 15.
* Precision closes joints 1, 2 of each non-thumb finger (the distal joint stays open) and
  thumb 14, 15.
* The finger base joints (0, 4, 8) and thumb 12, 13 keep the planner's values.

Each finger closes at constant velocity and stops on its own when its closing joints stall, as in
the authors' controller (joint velocities ≈ 0), whatever blocks it: the object, another finger,
the palm or the table. A joint counts as stalled when it moves slower than ``stall_speed`` while
its target is *pinned*: ``max_lead`` ahead of it (the servo pushes and the joint does not follow)
or at its upper limit. A free joint follows its target closely, so the pin test tells "blocked"
from "not started yet" or "moving"; no contact sensing is needed (measured: fingers blocked by
the thumb or by each other never touch the object, and a touch requirement kept them closing
until the timeout). A stopped finger keeps its targets, and so keeps pushing. When every finger
has stopped (or at the timeout) the grip is stiffened: each closing joint's target is set a fixed
angle past its measured angle, so the servos push at (up to) their force limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType

__all__ = ["CLOSING_JOINTS", "PRECISION_MODES", "CloseConfig", "FingerCloser"]

#: Allegro joint indices closed by each grasp type's controller.
CLOSING_JOINTS: dict[GraspType, tuple[int, ...]] = {
    GraspType.POWER: (1, 2, 3, 5, 6, 7, 9, 10, 11, 14, 15),
    GraspType.PRECISION: (1, 2, 5, 6, 9, 10, 14, 15),
}
#: Precision controllers (:attr:`CloseConfig.precision_mode`).
PRECISION_MODES: tuple[str, ...] = ("pinch", "joint")
#: Finger of each Allegro joint index (0 index, 1 middle, 2 ring, 3 thumb).
FINGER_OF_JOINT: tuple[int, ...] = tuple(i // 4 for i in range(16))


@dataclass(frozen=True)
class CloseConfig:
    """Closing-controller parameters.

    Attributes:
        finger_speed: Closing velocity of non-thumb finger joints [rad/s]. The authors' code used
            0.2; we close 8x faster to keep trials short (measured in docs/performance.md).
        thumb_speed: Closing velocity of thumb joints [rad/s] (code: 0.25, scaled the same).
        max_lead: Largest allowed gap between a joint's target and its measured angle [rad]
            (more lets fingers slam into and sink into objects: docs/performance.md).
        stall_speed: A closing joint with a pinned target has stalled when it moves slower than
            this [rad/s].
        pin_tolerance: A target is pinned when it is within this of ``max_lead`` ahead of its
            joint, or of the joint's upper limit [rad].
        stall_steps: Consecutive control steps with every closing joint stalled that stop a
            finger.
        timeout: Longest closing phase [s].
        squeeze: Angle past the stop angle the targets are set to when stiffening [rad].
        precision_mode: The precision controller: ``"pinch"`` (default, fingertip space:
            :class:`~grasp_type_bench.sim.pinch.PinchCloser`) or ``"joint"`` (the paper's:
            constant joint speeds, this class).
        pinch_fingers: Fingers that pinch against the thumb (``"pinch"`` mode).
        pinch_speed: Speed of the fingertip targets toward the pinch point [m/s].
        pinch_lead: Largest distance of a fingertip target ahead of its tip [m].
        pinch_stall_speed: A tip with a pinned target has stalled below this speed [m/s].
        pinch_overshoot: A tip that misses stops this far past the pinch point [m].
        pinch_squeeze: Distance past the contact the tip targets are set to when stiffening [m].
        pinch_grip: Largest lead of a closing joint's target over the joint when the pinch
            stiffens [rad]; at the servos' gain (3 N m/rad) 0.4 rad asks for more than their
            0.7 N m limit, so they push at the limit.
    """

    finger_speed: float = 1.6
    thumb_speed: float = 2.0
    max_lead: float = 0.2
    stall_speed: float = 0.2
    pin_tolerance: float = 0.02
    stall_steps: int = 3
    timeout: float = 2.5
    squeeze: float = 0.3
    precision_mode: str = "pinch"
    pinch_fingers: tuple[str, ...] = ("index", "middle", "ring")
    pinch_speed: float = 0.15
    pinch_lead: float = 0.01
    pinch_stall_speed: float = 0.01
    pinch_overshoot: float = 0.02
    pinch_squeeze: float = 0.06
    pinch_grip: float = 0.4

    def __post_init__(self) -> None:
        for name in (
            "finger_speed",
            "thumb_speed",
            "max_lead",
            "stall_speed",
            "pin_tolerance",
            "timeout",
            "squeeze",
            "pinch_speed",
            "pinch_lead",
            "pinch_stall_speed",
            "pinch_overshoot",
            "pinch_squeeze",
            "pinch_grip",
        ):
            if not getattr(self, name) > 0:
                raise ConfigError(f"CloseConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if self.pin_tolerance >= self.max_lead:
            raise ConfigError(
                f"CloseConfig.pin_tolerance must be < max_lead ({self.max_lead!r}), got "
                f"{self.pin_tolerance!r}"
            )
        if self.stall_steps < 1:
            raise ConfigError(f"CloseConfig.stall_steps must be >= 1, got {self.stall_steps!r}")
        if self.precision_mode not in PRECISION_MODES:
            raise ConfigError(
                f"CloseConfig.precision_mode {self.precision_mode!r} unknown; valid: "
                f"{list(PRECISION_MODES)}"
            )
        fingers = tuple(self.pinch_fingers)
        if (
            not fingers
            or len(set(fingers)) != len(fingers)
            or any(f not in ("index", "middle", "ring") for f in fingers)
        ):
            raise ConfigError(
                "CloseConfig.pinch_fingers must be distinct names among 'index', 'middle', "
                f"'ring', got {self.pinch_fingers!r}"
            )
        object.__setattr__(self, "pinch_fingers", fingers)


class FingerCloser:
    """State machine closing the fingers of one grasp.

    Args:
        grasp_type: Selects the closing joints.
        start_targets: (16,) servo targets at the start of closing [rad].
        limits: (16, 2) joint limits [rad].
        config: Controller parameters.
        dt: Control period [s].
    """

    def __init__(
        self,
        grasp_type: GraspType,
        start_targets: np.ndarray,
        limits: np.ndarray,
        config: CloseConfig,
        dt: float,
    ) -> None:
        self._joints = np.array(CLOSING_JOINTS[grasp_type])
        self._finger = np.array([FINGER_OF_JOINT[j] for j in self._joints])
        speed = np.where(self._finger == 3, config.thumb_speed, config.finger_speed)
        self._step = speed * dt
        self._upper = limits[self._joints, 1]
        self._targets = np.array(start_targets, dtype=np.float64)
        self._config = config
        # (4, n) membership of the closing joints in the fingers, for one vectorised stall test
        self._member = self._finger[None, :] == np.arange(4)[:, None]
        self._stall_count = np.zeros(4, dtype=int)
        # fingers with no closing joint are stopped from the start
        self._stopped = ~self._member.any(axis=1)

    @property
    def done(self) -> bool:
        """Every finger has stopped."""
        return bool(self._stopped.all())

    @property
    def targets(self) -> np.ndarray:
        """(16,) current servo targets [rad]."""
        return self._targets

    def update(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Advance one control step.

        Args:
            qpos: (16,) measured hand joint angles [rad].
            qvel: (16,) measured hand joint velocities [rad/s].

        Returns:
            (16,) new servo targets [rad].
        """
        cfg = self._config
        q = qpos[self._joints]
        moving = ~self._stopped[self._finger]
        cap = np.minimum(q + cfg.max_lead, self._upper)
        old = self._targets[self._joints]
        new = np.where(moving, np.minimum(old + self._step, cap), old)
        self._targets[self._joints] = new
        stalled = (np.abs(qvel[self._joints]) < cfg.stall_speed) & (new >= cap - cfg.pin_tolerance)
        # a moving finger counts the control steps with all its closing joints stalled in a row
        all_stalled = ~(self._member & ~stalled).any(axis=1)
        running = ~self._stopped
        self._stall_count = np.where(
            running, np.where(all_stalled, self._stall_count + 1, 0), self._stall_count
        )
        # a stopped finger's targets stay: it keeps pushing
        self._stopped |= running & (self._stall_count >= cfg.stall_steps)
        return self._targets

    def stiffen(self, qpos: np.ndarray) -> np.ndarray:
        """Set closing-joint targets ``squeeze`` past their measured angles (within limits)."""
        q = qpos[self._joints]
        self._targets[self._joints] = np.minimum(q + self._config.squeeze, self._upper)
        return self._targets
