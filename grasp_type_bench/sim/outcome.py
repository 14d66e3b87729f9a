"""The outcome of one grasp trial, and the closed list of failure reasons."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

__all__ = ["FailureReason", "TrialOutcome"]


class FailureReason(str, enum.Enum):
    """Why a trial did not succeed (closed list; ``none`` = success).

    ``unreachable``: no arm IK solution for the pre-grasp, grasp or lift pose.
    ``pregrasp_collision``: at the pre-grasp pose (10 cm behind the grasp) the robot already
    touches the object or the arm the table, or the hand is in the table.
    ``approach_collision``: during the approach the arm touched the table or the object, the
    hand went into the table, or the hand touched the object before the last centimetres.
    ``no_contact``: the fingers closed without touching the object.
    ``lift_failed``: the object did not end at least 5 cm above its rest height, off the table,
    held by the hand through the hold.
    ``wrong_type``: lifted, but the executed grasp type differs from the planned one.
    ``sim_unstable``: the physics diverged (a non-finite state, or MuJoCo's bad qpos / qvel /
    qacc warning, after which it resets the data itself), or the trial started from a
    non-finite state.
    """

    NONE = "none"
    UNREACHABLE = "unreachable"
    PREGRASP_COLLISION = "pregrasp_collision"
    APPROACH_COLLISION = "approach_collision"
    NO_CONTACT = "no_contact"
    LIFT_FAILED = "lift_failed"
    WRONG_TYPE = "wrong_type"
    SIM_UNSTABLE = "sim_unstable"


@dataclass(frozen=True)
class TrialOutcome:
    """What happened in one trial.

    Attributes:
        planned_type: The grasp type the action asked for (``"precision"``/``"power"``); the
            type ``type_match`` and ``success`` are judged against (the benchmark's requested
            type: it executes only plans of that type).
        executed_type: Type judged from contacts at the end of the hold (``"none"`` if no contact).
        lift_success: The paper's rule: the object ends >= 5 cm above its rest height, off
            the table, and touched the hand at every control period of the hold.
        in_hand: At the end, the object touches the hand and moved < 3 cm relative to the palm
            since the fingers closed.
        failure_reason: One of :class:`FailureReason` values.
        contacts: Normal force per hand link at the end of the hold [N].
        object_displacement_in_palm: Object motion relative to the palm from closed to end [m].
        object_rise: Object height gain over its rest height [m].
        sim_time: Simulated time of the step [s].
        steps: Physics steps taken.
        detail: Free-form extra information (e.g. IK errors), JSON-serialisable.
    """

    planned_type: str
    executed_type: str
    lift_success: bool
    in_hand: bool
    failure_reason: str
    contacts: dict[str, float] = field(default_factory=dict)
    object_displacement_in_palm: float = 0.0
    object_rise: float = 0.0
    sim_time: float = 0.0
    steps: int = 0
    detail: dict[str, Any] = field(default_factory=dict)

    @property
    def type_match(self) -> bool:
        """Executed type equals the planned type."""
        return self.executed_type == self.planned_type

    @property
    def success(self) -> bool:
        """The paper's success: a successful lift with the planned grasp type."""
        return self.lift_success and self.type_match

    def to_info(self) -> dict[str, Any]:
        """The env's ``info`` entries for this outcome (JSON-serialisable)."""
        return {
            "planned_type": self.planned_type,
            "executed_type": self.executed_type,
            "lift_success": self.lift_success,
            "in_hand": self.in_hand,
            "type_match": self.type_match,
            "success": self.success,
            "failure_reason": self.failure_reason,
            "contacts": dict(self.contacts),
            "object_displacement_in_palm": self.object_displacement_in_palm,
            "object_rise": self.object_rise,
            "sim_time": self.sim_time,
            "steps": self.steps,
            "detail": dict(self.detail),
        }
