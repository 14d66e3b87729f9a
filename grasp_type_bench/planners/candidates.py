"""Grasp candidates sampled around an object's points: top and side grasps per grasp type.

The sampler needs only points on the object (the true mesh's vertices for the privileged oracle,
or a perceived cloud) and the table height. A candidate is a palm pose and a preshape:

* **side** grasps approach horizontally from an azimuth, the thumb up or down; the palm faces a
  grasp point at a sampled height, ``standoff`` out from the object's surface under the palm;
* **top** grasps approach straight down, the fingers pointing along a sampled horizontal
  direction; the palm ``standoff`` above the highest point under it.

Power grasps wrap the hand around the object: along the fingers, the palm centre sits
``finger_offset`` behind the grasp point, so the finger bases (4.75 cm ahead of the palm centre on
the Allegro) pass the object's centre line by ``0.0475 - finger_offset``. Precision grasps pinch
it: the palm is placed so that the preshape's pinch point (midway between the thumb tip and the
finger tips, where the pinch controller closes them:
:func:`~grasp_type_bench.sim.pinch.pinch_point_in_palm`) lies on the grasp point, inside the
object, ``pinch_depth`` below its top for top grasps. Each draw comes from the caller's
generator, so the same seed gives the same candidates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from grasp_type_bench._linalg import cross3, matmul, norm
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim.constants import PRESHAPE_LIMITS
from grasp_type_bench.sim.pinch import pinch_point_in_palm
from grasp_type_bench.sim.poses import matrix_to_pose

__all__ = ["CandidateConfig", "GraspCandidate", "sample_candidates"]

#: Half extents of the palm's inner face: across (palm y) and along the fingers (palm z) [m]
#: (the Allegro palm box, assets/robots/allegro_right.xml).
PALM_HALF_WIDTH = 0.0565
PALM_HALF_LENGTH = 0.0475


@dataclass(frozen=True)
class GraspCandidate:
    """One candidate grasp.

    Attributes:
        grasp_type: The type it is meant to execute.
        palm_pose: (7,) palm-site pose in the world [m, unit quaternion (w, x, y, z)].
        preshape: (8,) preshape joints [rad] (action order).
        kind: ``"top"`` or ``"side"``.
        params: The sampled parameters (JSON-serialisable), for diagnostics.
    """

    grasp_type: GraspType
    palm_pose: np.ndarray
    preshape: np.ndarray
    kind: str
    params: dict[str, Any]

    def to_action(self) -> dict[str, Any]:
        """The env action of this candidate."""
        return {
            "grasp_type": int(self.grasp_type),
            "palm_pose": np.array(self.palm_pose),
            "preshape": np.array(self.preshape),
        }


def _range(name: str, value: tuple[float, float]) -> tuple[float, float]:
    lo, hi = (float(v) for v in value)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ConfigError(f"CandidateConfig.{name} must be a (low, high) range, got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class CandidateConfig:
    """Sampling ranges of :func:`sample_candidates` (uniform in each range).

    Attributes:
        top_share: Share of top grasps among the candidates (the rest are side grasps).
        power_standoff: Palm-to-surface distance of power grasps [m].
        precision_standoff: Palm-to-surface distance of precision grasps [m].
        finger_offset: Palm centre behind the grasp point along the fingers [m].
        side_height: Grasp point height as a share of the object's height (side grasps).
        side_min_height: Lowest grasp point above the table for side grasps [m].
        surface_point_share: Share of candidates centred on an object point (moved
            ``surface_inset`` toward the object's centre line) rather than on the centre line
            itself: rims, handles and wings, graspable away from the middle.
        surface_inset: How far such a point is moved inward [m].
        power_wrap_share: Share of power candidates placed to wrap the object (palm
            ``power_standoff`` from its surface); the others put the grasp point between the
            thumb and the finger tips, nearer the palm than a pinch (for low and thin objects).
        pinch_depth: Depth of the pinch point below the object's top for precision top
            grasps [m], at most half the object's height (measured: pinches 1-4 cm below the
            top of the paper objects held in 38 % of the feasible candidates, 4-8 cm in 70 %,
            ``benchmarks/bench_grasp_ceiling.py``).
        side_elevation: Range of the approach's downward tilt of side grasps [deg] (0:
            horizontal); tilted approaches reach low objects with the palm.
        azimuth_span: With a robot position given, side grasps come from within this angle of
            the direction to the robot and top grasps point their fingers within it of the
            direction away from it [deg] (180: every direction). An arm reaches few others.
        power_preshape: (8, 2) preshape ranges of power grasps [rad] (action order).
        precision_preshape: (8, 2) preshape ranges of precision grasps [rad].
    """

    top_share: float = 0.4
    power_standoff: tuple[float, float] = (0.0, 0.03)
    precision_standoff: tuple[float, float] = (0.02, 0.07)
    finger_offset: tuple[float, float] = (0.01, 0.07)
    side_height: tuple[float, float] = (0.25, 0.75)
    side_min_height: float = 0.065
    surface_point_share: float = 0.3
    surface_inset: float = 0.01
    power_wrap_share: float = 0.6
    pinch_depth: tuple[float, float] = (0.04, 0.08)
    side_elevation: tuple[float, float] = (0.0, 45.0)
    azimuth_span: float = 110.0
    power_preshape: tuple[tuple[float, float], ...] = (
        (-0.15, 0.15),
        (0.0, 0.4),
        (-0.15, 0.15),
        (0.0, 0.4),
        (-0.15, 0.15),
        (0.0, 0.4),
        (0.9, 1.396),
        (0.2, 0.9),
    )
    precision_preshape: tuple[tuple[float, float], ...] = (
        (-0.15, 0.15),
        (0.1, 0.7),
        (-0.15, 0.15),
        (0.1, 0.7),
        (-0.15, 0.15),
        (0.1, 0.7),
        (1.0, 1.396),
        (0.3, 1.0),
    )

    def __post_init__(self) -> None:
        for name in ("top_share", "surface_point_share", "power_wrap_share"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(
                    f"CandidateConfig.{name} must be in [0, 1], got {getattr(self, name)!r}"
                )
        if not 0.0 < self.azimuth_span <= 180.0:
            raise ConfigError(
                f"CandidateConfig.azimuth_span must be in (0, 180] deg, got {self.azimuth_span}"
            )
        for name in (
            "power_standoff",
            "precision_standoff",
            "finger_offset",
            "side_height",
            "side_elevation",
            "pinch_depth",
        ):
            object.__setattr__(self, name, _range(name, getattr(self, name)))
        lo, hi = PRESHAPE_LIMITS[:, 0], PRESHAPE_LIMITS[:, 1]
        for name in ("power_preshape", "precision_preshape"):
            ranges = np.asarray(getattr(self, name), dtype=np.float64)
            if ranges.shape != (8, 2) or np.any(ranges[:, 0] > ranges[:, 1]):
                raise ConfigError(f"CandidateConfig.{name} must be 8 (low, high) ranges [rad]")
            if np.any(ranges[:, 0] < lo - 1e-9) or np.any(ranges[:, 1] > hi + 1e-9):
                raise ConfigError(
                    f"CandidateConfig.{name} leaves the preshape limits {PRESHAPE_LIMITS.tolist()}"
                )
            object.__setattr__(self, name, tuple(map(tuple, ranges.tolist())))


def _frame(approach: np.ndarray, fingers: np.ndarray) -> np.ndarray:
    """Palm rotation (columns x = approach, y = thumb side, z = fingers).

    In Python floats, with the operations and the order of :func:`norm` and :func:`matmul`
    (``0.0 + a0*b0 + a1*b1 + a2*b2``, how numpy sums three products): the same bits at a
    fraction of their cost on 3-vectors (the sampler builds one frame per candidate)."""
    a0, a1, a2 = (float(v) for v in approach)
    f0, f1, f2 = (float(v) for v in fingers)
    n = math.sqrt(0.0 + a0 * a0 + a1 * a1 + a2 * a2)
    x0, x1, x2 = a0 / n, a1 / n, a2 / n
    d = 0.0 + f0 * x0 + f1 * x1 + f2 * x2
    z0, z1, z2 = f0 - d * x0, f1 - d * x1, f2 - d * x2
    n = math.sqrt(0.0 + z0 * z0 + z1 * z1 + z2 * z2)
    z0, z1, z2 = z0 / n, z1 / n, z2 / n
    y0, y1, y2 = (float(v) for v in cross3((z0, z1, z2), (x0, x1, x2)))
    return np.array([[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]])


def _surface_distance(points: np.ndarray, centre: np.ndarray, rot: np.ndarray) -> float | None:
    """How far in front of the palm centre (along palm x) the nearest object point under the
    palm face lies [m], or None when no point is under it.

    ``(points - centre) @ rot`` column by column, as :func:`matmul` sums it (``0.0 + d0*r0k +
    d1*r1k + d2*r2k``, elementwise): the same bits without its (N, 3, 3) products, and the
    along-x column only for the points under the palm."""
    d = points - centre
    d0, d1, d2 = d[:, 0], d[:, 1], d[:, 2]
    r = rot
    across = 0.0 + d0 * r[0, 1] + d1 * r[1, 1] + d2 * r[2, 1]
    along = 0.0 + d0 * r[0, 2] + d1 * r[1, 2] + d2 * r[2, 2]
    under = (np.abs(across) <= PALM_HALF_WIDTH) & (np.abs(along) <= PALM_HALF_LENGTH)
    if not under.any():
        return None
    ahead = 0.0 + d0[under] * r[0, 0] + d1[under] * r[1, 0] + d2[under] * r[2, 0]
    return float(ahead.min())


def _candidate(
    points: np.ndarray,
    rot: np.ndarray,
    grasp_point: np.ndarray,
    standoff: float,
    finger_offset: float,
) -> np.ndarray | None:
    """Palm position: ``standoff`` from the surface under the palm, ``finger_offset`` behind the
    grasp point along the fingers (None when the palm faces no part of the object)."""
    centre = grasp_point - rot[:, 2] * finger_offset
    # start well outside along -x, then move in until the face is standoff from the surface
    start = centre - rot[:, 0] * 1.0
    gap = _surface_distance(points, start, rot)
    if gap is None:
        return None
    return np.asarray(start + rot[:, 0] * (gap - standoff))


def _grasp_point(
    pts: np.ndarray,
    centre: np.ndarray,
    z: float,
    band: float,
    surface: bool,
    inset: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """The point the grasp is centred on: on the object's vertical centre line at height ``z``,
    or (``surface``) an object point within ``band`` of that height, moved ``inset`` toward the
    centre line (a rim, a handle, a wing: parts a hand can pinch away from the middle)."""
    if surface:
        near = pts[np.abs(pts[:, 2] - z) <= band]
        if len(near):
            p = near[int(rng.integers(len(near)))].copy()
            inward = centre[:2] - p[:2]
            dist = norm(inward)
            if dist > 1e-9:
                p[:2] += inward / dist * min(inset, dist)
            return p
    return np.array([centre[0], centre[1], z])


def sample_candidates(
    points: np.ndarray,
    table_z: float,
    grasp_type: GraspType,
    rng: np.random.Generator,
    n: int,
    config: CandidateConfig | None = None,
    robot_xy: tuple[float, float] | None = None,
) -> list[GraspCandidate]:
    """``n`` candidate grasps (fewer when some face no part of the object).

    Args:
        points: (N, 3) points on the object in the world [m] (N >= 1).
        table_z: Height of the table top [m].
        grasp_type: The type to sample for (picks the standoff and preshape ranges).
        rng: The generator every draw comes from.
        n: Number of draws.
        config: Sampling ranges.
        robot_xy: Where the arm stands [m] (directions then within ``azimuth_span`` of it), or
            None (a floating hand: every direction).
    """
    cfg = config or CandidateConfig()
    pts = np.asarray(points, dtype=np.float64)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lo + hi)
    height = float(hi[2] - table_z)
    power = grasp_type == GraspType.POWER
    standoffs = cfg.power_standoff if power else cfg.precision_standoff
    ranges = np.asarray(cfg.power_preshape if power else cfg.precision_preshape)
    span = math.radians(cfg.azimuth_span) if robot_xy is not None else math.pi
    toward = 0.0
    if robot_xy is not None:
        toward = math.atan2(robot_xy[1] - centre[1], robot_xy[0] - centre[0])
    out: list[GraspCandidate] = []
    for _ in range(n):
        top = bool(rng.random() < cfg.top_share)
        # side: direction from the object to the palm; top: direction of the fingers
        angle = float(rng.uniform(-span, span)) + (toward if not top else toward + math.pi)
        standoff = float(rng.uniform(*standoffs))
        offset = float(rng.uniform(*cfg.finger_offset))
        preshape = rng.uniform(ranges[:, 0], ranges[:, 1])
        surface = bool(rng.random() < cfg.surface_point_share)
        wrap = power and bool(rng.random() < cfg.power_wrap_share)
        horizontal = np.array([math.cos(angle), math.sin(angle), 0.0])
        if top:
            rot = _frame(np.array([0.0, 0.0, -1.0]), horizontal)
            depth = float(rng.uniform(*cfg.pinch_depth))
            # a pinch deep enough to reach vertical walls, at most halfway down the object
            z = hi[2] if wrap else max(hi[2] - depth, table_z + 0.5 * height)
            params: dict[str, Any] = {"azimuth": angle}
        else:
            up = 1.0 if rng.random() < 0.5 else -1.0
            tilt = math.radians(float(rng.uniform(*cfg.side_elevation)))
            approach = -horizontal * math.cos(tilt) - np.array([0.0, 0.0, math.sin(tilt)])
            rot = _frame(approach, cross3(approach, (0.0, 0.0, up)))
            share = float(rng.uniform(*cfg.side_height))
            z = min(max(table_z + cfg.side_min_height, table_z + share * height), hi[2])
            params = {
                "azimuth": angle,
                "thumb_up": up > 0,
                "height_share": share,
                "elevation_deg": math.degrees(tilt),
            }
        point = _grasp_point(pts, centre, z, 0.02, surface, cfg.surface_inset, rng)
        if wrap:
            pos = _candidate(pts, rot, point, standoff, offset)
            if pos is None:
                continue
            params.update(standoff=standoff, finger_offset=offset)
        else:
            # the grasp point between the thumb and the finger tips: at the pinch point for a
            # pinch, nearer the palm for a power grasp (the fingers curl around it)
            reach = 1.0 if not power else float(rng.uniform(0.5, 1.0))
            pos = point - matmul(rot, reach * pinch_point_in_palm(preshape))
            params.update(reach=reach)
        params.update(placement="wrap" if wrap else "centre", surface_point=surface)
        params.update(grasp_point=[round(float(v), 4) for v in point])
        tf = np.eye(4)
        tf[:3, :3], tf[:3, 3] = rot, pos
        out.append(
            GraspCandidate(
                grasp_type, matrix_to_pose(tf), preshape, "top" if top else "side", params
            )
        )
    return out
