"""The type-specific closing controllers (paper Sec. IV-A, REFERENCE.md §5).

* Power closes joints 1, 2, 3 of each non-thumb finger and thumb joints 14, 15.
* Precision closes joints 1, 2 of each non-thumb finger (the distal joint stays open) and
  thumb 14, 15.
* The finger base joints (0, 4, 8) and thumb 12, 13 keep the planner's values.

Each finger closes at constant velocity and stops on its own when it touches the object and its
closing joints stall (FINDINGS.md: with force-limited servos a velocity test alone only ends on a
timeout). Then the grip is stiffened: each closing joint's target is set a fixed angle past where
it stopped, so the servos push at (up to) their force limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType

__all__ = ["CLOSING_JOINTS", "CloseConfig", "FingerCloser"]

#: Allegro joint indices closed by each grasp type's controller.
CLOSING_JOINTS: dict[GraspType, tuple[int, ...]] = {
    GraspType.POWER: (1, 2, 3, 5, 6, 7, 9, 10, 11, 14, 15),
    GraspType.PRECISION: (1, 2, 5, 6, 9, 10, 14, 15),
}
#: Finger of each Allegro joint index (0 index, 1 middle, 2 ring, 3 thumb).
FINGER_OF_JOINT: tuple[int, ...] = tuple(i // 4 for i in range(16))


@dataclass(frozen=True)
class CloseConfig:
    """Closing-controller parameters.

    Attributes:
        finger_speed: Closing velocity of non-thumb finger joints [rad/s]. The authors' code used
            0.2; we close 4x faster to keep trials short (a sweep is in docs/physics.md).
        thumb_speed: Closing velocity of thumb joints [rad/s] (code: 0.25, scaled the same).
        max_lead: Largest allowed gap between a joint's target and its measured angle [rad]
            (FINDINGS.md: more lets fingers slam into and sink into objects).
        stall_speed: A finger has stalled when all its closing joints move slower than this [rad/s].
        stall_steps: Consecutive control steps of contact + stall that stop a finger.
        timeout: Longest closing phase [s].
        squeeze: Angle past the stop angle the targets are set to when stiffening [rad].
    """

    finger_speed: float = 0.8
    thumb_speed: float = 1.0
    max_lead: float = 0.2
    stall_speed: float = 0.05
    stall_steps: int = 3
    timeout: float = 2.5
    squeeze: float = 0.3

    def __post_init__(self) -> None:
        for name in (
            "finger_speed",
            "thumb_speed",
            "max_lead",
            "stall_speed",
            "timeout",
            "squeeze",
        ):
            if not getattr(self, name) > 0:
                raise ConfigError(f"CloseConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if self.stall_steps < 1:
            raise ConfigError(f"CloseConfig.stall_steps must be >= 1, got {self.stall_steps!r}")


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
        self._stopped = np.zeros(4, dtype=bool)
        self._stall_count = np.zeros(4, dtype=int)
        for finger in range(4):  # fingers with no closing joint are stopped from the start
            self._stopped[finger] = not np.any(self._finger == finger)

    @property
    def done(self) -> bool:
        """Every finger has stopped."""
        return bool(self._stopped.all())

    @property
    def targets(self) -> np.ndarray:
        """(16,) current servo targets [rad]."""
        return self._targets

    def update(self, qpos: np.ndarray, qvel: np.ndarray, touching: np.ndarray) -> np.ndarray:
        """Advance one control step.

        Args:
            qpos: (16,) measured hand joint angles [rad].
            qvel: (16,) measured hand joint velocities [rad/s].
            touching: (4,) whether each finger touches the object.

        Returns:
            (16,) new servo targets [rad].
        """
        q = qpos[self._joints]
        moving = ~self._stopped[self._finger]
        ahead = np.minimum(self._targets[self._joints] + self._step, q + self._config.max_lead)
        new = np.where(moving, np.minimum(ahead, self._upper), self._targets[self._joints])
        self._targets[self._joints] = new
        slow = np.abs(qvel[self._joints]) < self._config.stall_speed
        at_limit = q >= self._upper - 1e-3
        for finger in np.flatnonzero(~self._stopped):
            mask = self._finger == finger
            stalled = bool(np.all(slow[mask] | at_limit[mask]))
            if bool(np.all(at_limit[mask])) or (stalled and touching[finger]):
                self._stall_count[finger] += 1
            else:
                self._stall_count[finger] = 0
            if self._stall_count[finger] >= self._config.stall_steps:
                self._stopped[finger] = True
                self._targets[self._joints[mask]] = q[mask]
        return self._targets

    def stiffen(self, qpos: np.ndarray) -> np.ndarray:
        """Set closing-joint targets ``squeeze`` past their measured angles (within limits)."""
        q = qpos[self._joints]
        self._targets[self._joints] = np.minimum(q + self._config.squeeze, self._upper)
        return self._targets
