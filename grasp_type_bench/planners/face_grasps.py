"""Palm placement on a box face from the hand's real geometry (the feasible heuristic's rule).

The paper's rule puts the palm a fixed standoff out from the face (6 cm precision, 3 cm power)
with the thumb at full opposition: the straight thumb then reaches 12 cm out of the palm, through
the object (docs/planners.md). Here the standoff follows from the preshape:

* **precision**: the palm is placed so that the preshape's pinch point (midway between the thumb
  tip and the finger tips, where the pinch controller closes them,
  :func:`~grasp_type_bench.sim.pinch.pinch_point_in_palm`) lies inside the box behind the face:
  on the box's centre line at the face's height for a side face, ``pinch_depth`` below the top
  (at most half the height) for the top face;
* **power**: the palm face is ``power_standoff`` out from the face, moved back along the fingers by
  ``finger_offset`` so that the finger bases pass the box's centre line and the fingers wrap it.

Side grasps keep the palm centre at least ``side_min_height`` above the table (the thumb is up,
the ring finger's side of the hand reaches 6.5 cm below the palm centre).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasp_type_bench._linalg import matmul
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners.faces import BoxFace
from grasp_type_bench.sim.pinch import pinch_point_in_palm

__all__ = ["FacePlacement", "place_on_face"]


@dataclass(frozen=True)
class FacePlacement:
    """Geometry of the placement rule (module docstring).

    Attributes:
        power_standoff: Palm-to-face distance of power grasps [m].
        finger_offset: Palm centre behind the box's centre line along the fingers, power [m].
        pinch_depth: Pinch point below the box top for precision top grasps [m].
        side_min_height: Lowest palm-centre height above the table for side grasps [m].
    """

    power_standoff: float = 0.015
    finger_offset: float = 0.03
    pinch_depth: float = 0.05
    side_min_height: float = 0.065


def place_on_face(
    face: BoxFace,
    box_center: np.ndarray,
    box_top_z: float,
    table_z: float,
    rotation: np.ndarray,
    preshape: np.ndarray,
    grasp_type: GraspType,
    rule: FacePlacement,
    height: float | None = None,
) -> np.ndarray:
    """(3,) palm position for a grasp on ``face`` with palm ``rotation`` (columns: approach,
    thumb side, fingers) and ``preshape``.

    Args:
        face: The box face grasped.
        box_center: (3,) the box centre [m].
        box_top_z: Height of the box top [m].
        table_z: Height of the table under the box [m].
        rotation: (3, 3) palm rotation in the world.
        preshape: (8,) preshape joints [rad].
        grasp_type: Precision (pinch point inside) or power (wrap).
        rule: Placement distances.
        height: Height of the grasp on a side face [m]; None: the face centre's.
    """
    center = np.asarray(box_center, dtype=np.float64)
    approach, fingers = rotation[:, 0], rotation[:, 2]
    if face.is_top:
        depth = min(rule.pinch_depth, 0.5 * (box_top_z - table_z))
        inside = np.array([center[0], center[1], box_top_z - depth])
        surface = np.array([center[0], center[1], box_top_z])
    else:
        z = face.center[2] if height is None else float(height)
        z = float(np.clip(z, table_z + rule.side_min_height, max(box_top_z, table_z + 0.01)))
        inside = np.array([center[0], center[1], z])
        surface = face.center + (z - face.center[2]) * np.array([0.0, 0.0, 1.0])
    if grasp_type == GraspType.PRECISION:
        return np.asarray(inside - matmul(rotation, pinch_point_in_palm(preshape)))
    # power: the palm face standoff out from the surface, behind the centre line by the offset
    gap = float(matmul(inside - surface, approach))  # depth of the centre line behind the face
    along = inside - fingers * rule.finger_offset
    return np.asarray(along - approach * (gap + rule.power_standoff))
