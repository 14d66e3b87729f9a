"""Convex building blocks for the generated (built-in) objects.

Every function returns convex, closed :class:`trimesh.Trimesh` parts in metres. The parts of one
object touch but do not overlap, so the concatenated parts have the object's true volume and
inertia, and each part can be used directly as one MuJoCo collision hull (no CoACD needed).
Axes: z up, the object stands on z = 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise

import numpy as np
import trimesh

from grasp_type_bench._linalg import matmul, norm

__all__ = [
    "box",
    "frustum",
    "gable",
    "handle",
    "lathe",
    "shell",
]

#: Polygon sections of round parts: 32 keeps the facet error under 0.5 % of the radius and the
#: hull small (64 vertices per frustum).
SECTIONS = 32


def _hull(points: np.ndarray) -> trimesh.Trimesh:
    """Convex hull of a point set as a closed, outward-facing mesh."""
    mesh = trimesh.Trimesh(vertices=np.asarray(points, dtype=np.float64)).convex_hull
    assert mesh.is_volume, "generated part is not a closed volume"
    return mesh


def box(
    size: Sequence[float], center: Sequence[float] = (0.0, 0.0, 0.0), yaw: float = 0.0
) -> trimesh.Trimesh:
    """A box.

    Args:
        size: Edge lengths (x, y, z) [m].
        center: Centre of the box [m].
        yaw: Rotation about z [rad].
    """
    half = np.asarray(size, dtype=np.float64) / 2.0
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return _hull(matmul(corners, rot.T) + np.asarray(center, dtype=np.float64))


def _ring(radius: float, z: float, aspect: tuple[float, float], sections: int) -> np.ndarray:
    angles = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    return np.column_stack(
        [
            radius * aspect[0] * np.cos(angles),
            radius * aspect[1] * np.sin(angles),
            np.full_like(angles, z),
        ]
    )


def frustum(
    r0: float,
    r1: float,
    z0: float,
    z1: float,
    aspect: tuple[float, float] = (1.0, 1.0),
    center_xy: Sequence[float] = (0.0, 0.0),
    sections: int = SECTIONS,
) -> trimesh.Trimesh:
    """A (possibly elliptic) truncated cone between heights ``z0`` and ``z1``.

    Args:
        r0: Radius at ``z0`` [m] (0 gives a cone tip).
        r1: Radius at ``z1`` [m].
        z0: Bottom height [m].
        z1: Top height [m], greater than ``z0``.
        aspect: Scale of the radius along x and y (an elliptic section when they differ).
        center_xy: Axis position [m].
        sections: Polygon sections.
    """
    if z1 <= z0:
        raise ValueError(f"frustum needs z1 > z0, got z0={z0}, z1={z1}")
    offset = np.array([center_xy[0], center_xy[1], 0.0])
    rings = [_ring(max(r, 1e-5), z, aspect, sections) for r, z in ((r0, z0), (r1, z1))]
    return _hull(np.vstack(rings) + offset)


def lathe(
    profile: Sequence[tuple[float, float]],
    aspect: tuple[float, float] = (1.0, 1.0),
    center_xy: Sequence[float] = (0.0, 0.0),
) -> list[trimesh.Trimesh]:
    """A solid of revolution as stacked frustums.

    Args:
        profile: (z, radius) pairs with strictly increasing z [m].
        aspect: Elliptic scale of the section along x and y.
        center_xy: Axis position [m].
    """
    return [frustum(ra, rb, za, zb, aspect, center_xy) for (za, ra), (zb, rb) in pairwise(profile)]


def shell(
    profile: Sequence[tuple[float, float]],
    wall: float,
    sectors: int = 12,
) -> list[trimesh.Trimesh]:
    """The open-topped wall of a round vessel, as convex sectors.

    Args:
        profile: (z, outer radius) pairs with strictly increasing z [m].
        wall: Wall thickness [m].
        sectors: Angular sectors; each sector of each profile segment is one convex part.
    """
    parts = []
    edges = np.linspace(0.0, 2.0 * np.pi, sectors + 1)
    for (za, ra), (zb, rb) in pairwise(profile):
        for a0, a1 in pairwise(edges):
            # Three angles per sector keep the outer face close to the circle.
            angles = np.linspace(a0, a1, 3)
            points = [
                (r * np.cos(a), r * np.sin(a), z)
                for z, ro in ((za, ra), (zb, rb))
                for r in (ro - wall, ro)
                for a in angles
            ]
            parts.append(_hull(np.array(points)))
    return parts


def handle(
    attach_x: float,
    z_low: float,
    z_high: float,
    reach: float,
    thickness: Sequence[float] = (0.012, 0.02),
    segments: int = 7,
) -> list[trimesh.Trimesh]:
    """A D-shaped handle in the x-z plane, leaving a vessel's side at ``x = attach_x``.

    Args:
        attach_x: x of the vessel's outer wall where the handle starts [m].
        z_low: Height of the lower attachment [m].
        z_high: Height of the upper attachment [m].
        reach: How far the handle stands out from the wall [m].
        thickness: Cross-section (radial, along y) of the handle bar [m].
        segments: Convex segments along the arc.
    """
    zc, half = (z_low + z_high) / 2.0, (z_high - z_low) / 2.0
    t, w = thickness[0] / 2.0, thickness[1] / 2.0
    angles = np.linspace(np.pi / 2.0, -np.pi / 2.0, segments + 1)
    parts = []
    for a0, a1 in pairwise(angles):
        points = []
        for a in (a0, a1):
            # An elliptic arc: `reach` out along x, `half` along z, bar centred on the arc.
            centre = np.array([attach_x + reach * np.cos(a), 0.0, zc + half * np.sin(a)])
            normal = np.array([np.cos(a) / reach, 0.0, np.sin(a) / half])
            normal /= norm(normal)
            for dn in (-t, t):
                for dy in (-w, w):
                    points.append(centre + dn * normal + np.array([0.0, dy, 0.0]))
        parts.append(_hull(np.array(points)))
    # Attachment stubs join the arc's ends to the wall.
    for z in (z_low, z_high):
        parts.append(box((2.0 * t + 0.004, 2.0 * w, 2.0 * t), (attach_x - 0.002 + t, 0.0, z)))
    return parts


def gable(size: Sequence[float], base_z: float, height: float) -> trimesh.Trimesh:
    """A triangular-prism roof (a carton's gable top) with its ridge along y.

    Args:
        size: Footprint (x, y) [m].
        base_z: Height of the roof's base [m].
        height: Height of the ridge above the base [m].
    """
    hx, hy = size[0] / 2.0, size[1] / 2.0
    points = [(x, y, base_z) for x in (-hx, hx) for y in (-hy, hy)]
    points += [(0.0, y, base_z + height) for y in (-hy, hy)]
    return _hull(np.array(points))
