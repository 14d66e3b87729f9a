"""Settings of the heuristic planner (docs/method.md §4), as one frozen, validated dataclass."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.sim.constants import PRESHAPE_PLANNING_LIMITS

__all__ = ["BOX_FITS", "RULES", "SAMPLERS", "HeuristicConfig", "preshape_sampling_ranges"]

#: Values of :attr:`HeuristicConfig.rule`.
RULES: tuple[str, ...] = ("feasible", "paper")
#: Values of :attr:`HeuristicConfig.sampler`.
SAMPLERS: tuple[str, ...] = ("faces", "cloud")
#: Values of :attr:`HeuristicConfig.box_fit`.
BOX_FITS: tuple[str, ...] = ("perception", "upright")


@dataclass(frozen=True)
class HeuristicConfig:
    """Parameters of :class:`~grasp_type_bench.planners.HeuristicPlanner`.

    Attributes:
        precision_standoff: Palm distance out from the box face for precision grasps [m]. Paper
            Sec. IV-A: 6 cm from the centre of the bounding-box face.
        power_standoff: Palm distance out from the box face for power grasps [m]. Our choice,
            3 cm: close enough that the closing fingers wrap the object and the palm joins the
            contact (the authors' code used 3 cm side / 6 cm top in one place, 7 / 10 cm in
            another).
        precision_position_sigma: Std of the isotropic Gaussian noise on the palm position for
            precision grasps [m]. Paper Sec. IV-A: 2 cm.
        power_position_sigma: Same for power grasps [m]. Our choice, 1 cm: with the closer
            standoff, 2 cm noise would put many palms inside the object.
        orientation_sigma: Std of the palm orientation noise, a rotation vector drawn per axis
            [rad]. Our choice, 0.05 (about 3°); the paper says only "small".
        small_object_height: Objects whose box is lower than this are grasped from the top only
            [m] (docs/method.md §4: 3 cm).
        facing_cos_min: A side face is a candidate when the cosine between its outward normal and
            the direction to the camera (or to the robot base) exceeds this.
        table_clearance: Lowest palm height above the table plane for side-face grasps [m],
            applied after the noise, or 0 to place the palm exactly as the paper's rule does.
            Our choice, 8 cm: a side grasp has the thumb up, so the hand (ring finger side)
            reaches 6.9 cm below the palm centre (measured on the Allegro model); on objects
            lower than about 14 cm the literal rule puts the hand into the table.
        thumb_j0: Thumb rotation (preshape joint 6) [rad], or None for the paper's rule: its
            upper planning bound (full opposition; the straight thumb then reaches about 12 cm
            out along the palm normal, past a 6 cm standoff).
        robot_position: Robot base position in the world [m] (the arm stands at the origin).
        box_fit: Which bounding box the faces come from, relabelled to the axes nearest world
            x, y, z (docs/method.md §4). ``"upright"`` (default): perception's ``table_box``,
            standing on the table plane (vertical axis = table normal, footprint = minimum-area
            rectangle, bottom on the table). ``"perception"``: perception's box along the
            cloud's 3-D principal axes (the paper's object frame). On a partial view that box
            tilts (10-15° on an upright box, up to about 50° on lying bottles and cans,
            measured), and the thumb-up rule then points the fingers into the table; the
            paper does not say how its box was fitted.
        plan_noise: Whether :meth:`plan` adds the sampling noise (the paper tests the heuristic with
            the same noisy generator it collects data with). False gives the noise-free grasp:
            no pose noise and every preshape joint at the centre of its sampling range.
        default_type: Grasp type planned when ``plan`` is given none (``"precision"``: the
            paper's heuristic grasps are precision grasps).
        perception: Keyword arguments of ``PerceptionConfig`` (JSON-serialisable), or None for
            the defaults.
        rule: ``"feasible"`` (default): the palm placed from the hand's geometry
            (:mod:`~grasp_type_bench.planners.face_grasps`), the faces tried in a reach-aware
            order and every candidate checked against the perceived scene before it is returned
            (:class:`~grasp_type_bench.planners.scene_check.PerceivedSceneChecker`), as the
            paper's robot did with MoveIt. ``"paper"``: the paper's literal rule (face closest to
            the camera, fixed standoffs, no check).
        wrap_standoff: Palm-to-face distance of power grasps under the feasible rule [m].
        finger_offset: Palm centre behind the box's centre line along the fingers, power
            grasps under the feasible rule [m].
        pinch_depth: Pinch point below the box top for precision top grasps under the feasible
            rule [m] (at most half the box height).
        max_checks: Candidates checked per plan before giving up (``NoFeasiblePlanError``).
        max_arm_checks: Of those, how many may reach the arm's check (its IK dominates the
            planning time; the hand's own check comes first and costs about a millisecond).
        object_clearance: Smallest hand-box distance at the grasp pose [m] (feasible rule).
        palm_table_clearance: Smallest palm-table distance at the grasp pose [m].
        sampler: What :meth:`~grasp_type_bench.planners.HeuristicPlanner.sample` (data
            collection) draws from. ``"faces"`` (default): the noisy grasp on a random box face.
            ``"cloud"``: top and side grasps sampled around the perceived points, with
            preshapes over wide ranges (:meth:`~grasp_type_bench.planners.HeuristicPlanner.
            cloud_candidates`: the oracle's first sampling stage on the perceived cloud instead
            of the true mesh), the first feasible one taken (power grasps moved back until the
            hand clears the box, precision grasps as sampled); the learned planners' sampled
            starts come from the same distribution. Only with ``rule="feasible"``.
    """

    precision_standoff: float = 0.06
    power_standoff: float = 0.03
    precision_position_sigma: float = 0.02
    power_position_sigma: float = 0.01
    orientation_sigma: float = 0.05
    small_object_height: float = 0.03
    facing_cos_min: float = 0.1
    table_clearance: float = 0.08
    thumb_j0: float | None = None
    robot_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    box_fit: str = "upright"
    plan_noise: bool = True
    default_type: str = "precision"
    perception: dict[str, Any] | None = None
    rule: str = "feasible"
    wrap_standoff: float = 0.015
    finger_offset: float = 0.045
    pinch_depth: float = 0.05
    max_checks: int = 16
    max_arm_checks: int = 3
    object_clearance: float = 0.0
    palm_table_clearance: float = 0.005
    sampler: str = "faces"

    def __post_init__(self) -> None:
        for name in (
            "precision_standoff",
            "power_standoff",
            "precision_position_sigma",
            "power_position_sigma",
            "orientation_sigma",
            "small_object_height",
            "table_clearance",
            "wrap_standoff",
            "finger_offset",
            "pinch_depth",
            "object_clearance",
            "palm_table_clearance",
        ):
            _non_negative(name, getattr(self, name))
        if self.sampler not in SAMPLERS:
            raise ConfigError(
                f"HeuristicConfig.sampler must be one of {list(SAMPLERS)}, got {self.sampler!r}"
            )
        if self.rule not in RULES:
            raise ConfigError(
                f"HeuristicConfig.rule must be one of {list(RULES)}, got {self.rule!r}"
            )
        if (
            isinstance(self.max_checks, bool)
            or not isinstance(self.max_checks, int)
            or (self.max_checks < 1)
        ):
            raise ConfigError(
                f"HeuristicConfig.max_checks must be a positive integer, got {self.max_checks!r}"
            )
        if not (isinstance(self.facing_cos_min, (int, float)) and -1 < self.facing_cos_min < 1):
            raise ConfigError(
                f"HeuristicConfig.facing_cos_min must be a number in (-1, 1), "
                f"got {self.facing_cos_min!r}"
            )
        try:
            pos = tuple(float(v) for v in self.robot_position)
        except (TypeError, ValueError):
            pos = ()
        if len(pos) != 3 or not all(math.isfinite(v) for v in pos):
            raise ConfigError(
                f"HeuristicConfig.robot_position must be 3 finite numbers [m], "
                f"got {self.robot_position!r}"
            )
        object.__setattr__(self, "robot_position", pos)
        if self.box_fit not in BOX_FITS:
            raise ConfigError(
                f"HeuristicConfig.box_fit must be one of {list(BOX_FITS)}, got {self.box_fit!r}"
            )
        if self.thumb_j0 is not None:
            lo, hi = PRESHAPE_PLANNING_LIMITS[6]
            ok = isinstance(self.thumb_j0, (int, float)) and not isinstance(self.thumb_j0, bool)
            if not (ok and lo <= float(self.thumb_j0) <= hi):
                raise ConfigError(
                    f"HeuristicConfig.thumb_j0 must be None or a number in the thumb's planning "
                    f"range [{lo}, {hi}] [rad], got {self.thumb_j0!r}"
                )
        if not isinstance(self.plan_noise, bool):
            raise ConfigError(f"HeuristicConfig.plan_noise must be a bool, got {self.plan_noise!r}")
        object.__setattr__(self, "default_type", parse_grasp_type(self.default_type).label)
        if self.perception is not None and not isinstance(self.perception, dict):
            raise ConfigError(
                f"HeuristicConfig.perception must be a dict of PerceptionConfig fields or None, "
                f"got {self.perception!r}"
            )

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> HeuristicConfig:
        """Build from keyword arguments, naming unknown ones and listing the valid fields."""
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(kwargs) - set(valid))
        if unknown:
            raise ConfigError(
                f"unknown heuristic planner option(s) {unknown}; valid: {', '.join(valid)}"
            )
        return cls(**kwargs)

    def standoff(self, grasp_type: GraspType) -> float:
        """Palm standoff from the box face for ``grasp_type`` [m]."""
        return self.power_standoff if grasp_type == GraspType.POWER else self.precision_standoff

    def position_sigma(self, grasp_type: GraspType) -> float:
        """Palm position noise std for ``grasp_type`` [m]."""
        if grasp_type == GraspType.POWER:
            return self.power_position_sigma
        return self.precision_position_sigma


def _non_negative(name: str, value: object) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (ok and math.isfinite(float(value)) and float(value) >= 0.0):  # type: ignore[arg-type]
        raise ConfigError(f"HeuristicConfig.{name} must be a finite number >= 0, got {value!r}")


def preshape_sampling_ranges(
    limits: np.ndarray = PRESHAPE_PLANNING_LIMITS, thumb_j0: float | None = None
) -> np.ndarray:
    """The reduced preshape ranges the heuristic samples from (docs/method.md §4).

    Within the planning limits (mid = centre, span = width of a joint's range): finger j0 in
    mid ± 25 % of span; finger j1 in [mid − 50 % of span, mid]; thumb j0 at its upper bound;
    thumb j1 in mid ± 25 % of span.

    Args:
        limits: (8, 2) preshape limits [rad] in preshape order.
        thumb_j0: Fixed thumb rotation [rad] replacing the upper bound, or None.

    Returns:
        (8, 2) ``[low, high]`` per preshape joint [rad].
    """
    lo, hi = limits[:, 0], limits[:, 1]
    mid, span = 0.5 * (lo + hi), hi - lo
    ranges = np.empty((8, 2))
    for k in (0, 2, 4):  # index, middle, ring j0
        ranges[k] = (mid[k] - 0.25 * span[k], mid[k] + 0.25 * span[k])
    for k in (1, 3, 5):  # index, middle, ring j1
        ranges[k] = (mid[k] - 0.5 * span[k], mid[k])
    thumb = hi[6] if thumb_j0 is None else float(thumb_j0)
    ranges[6] = (thumb, thumb)  # thumb j0 (opposition): fully rotated by the paper's rule
    ranges[7] = (mid[7] - 0.25 * span[7], mid[7] + 0.25 * span[7])
    return ranges
