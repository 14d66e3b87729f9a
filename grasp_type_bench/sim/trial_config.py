"""The settings of one grasp trial: timing, motion, the approach's contact rule, thresholds."""

from __future__ import annotations

from dataclasses import dataclass, field

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.sim.contacts import TypeRule
from grasp_type_bench.sim.hand_control import CloseConfig
from grasp_type_bench.sim.motion import PROFILES

__all__ = ["TrialConfig"]


@dataclass(frozen=True)
class TrialConfig:
    """Timing and thresholds of a trial.

    Attributes:
        control_period: Time between control updates [s]; a whole number of physics time steps
            (:meth:`substeps`).
        backoff: Pre-grasp distance behind the grasp pose along the approach axis [m].
        approach_time: Duration of the approach from the pre-grasp to the grasp pose [s].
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
        motion_profile: Time profile of the approach and the lift along their paths
            (:data:`~grasp_type_bench.sim.motion.PROFILES`): ``"min_jerk"`` (default; ends at the
            planned pose without overshoot) or ``"linear"`` (constant speed, abrupt stop).
        grazing_distance: Hand-object contact during the last this much of the approach is
            allowed: a real hand touches what it is about to grasp [m]. Earlier hand-object
            contact fails the trial (``approach_collision``).
        table_penetration_max: Deepest palm-table contact tolerated during the pre-grasp and
            the approach, and finger-table contact at the pre-grasp [m]; deeper fails the trial.
            Arm contact with the table or the object always fails.
        digit_table_penetration_max: Deepest finger-table contact tolerated during the
            approach [m], or None (default): any, the fingers' force-limited servos yield to
            the table as a real hand's do when it picks up a low object.
        close: Closing-controller parameters.
        type_rule: Executed-type thresholds.
    """

    control_period: float = 0.02
    backoff: float = 0.1
    approach_time: float = 0.7
    approach_waypoints: int = 5
    settle_time: float = 0.1
    stiffen_time: float = 0.2
    lift_height: float = 0.15
    lift_time: float = 0.6
    lift_waypoints: int = 5
    hold_time: float = 0.3
    success_rise: float = 0.05
    in_hand_slip: float = 0.03
    motion_profile: str = "min_jerk"
    grazing_distance: float = 0.02
    table_penetration_max: float = 0.003
    digit_table_penetration_max: float | None = None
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
        for name in ("grazing_distance", "table_penetration_max", "digit_table_penetration_max"):
            if name == "digit_table_penetration_max" and self.digit_table_penetration_max is None:
                continue
            if not getattr(self, name) >= 0:
                raise ConfigError(f"TrialConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.motion_profile not in PROFILES:
            raise ConfigError(
                f"TrialConfig.motion_profile {self.motion_profile!r} unknown; valid: "
                f"{list(PROFILES)}"
            )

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
