"""Box-face geometry of the heuristic planner (docs/method.md §4, paper Sec. IV-A).

Pure functions on an oriented bounding box given as arrays (centre, rotation, extents), so they can
be checked on boxes with known answers. The planner in :mod:`.heuristic` feeds them the box that
perception fits to the segmented cloud.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasp_type_bench._linalg import cross3, matmul, norm

__all__ = [
    "BoxFace",
    "box_faces",
    "candidate_faces",
    "face_anchor",
    "palm_rotation",
]

_WORLD_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, eq=False)
class BoxFace:
    """One face of an oriented box.

    Attributes:
        name: ``"top"``, ``"bottom"`` or, for a side face, the world direction nearest its
            outward normal (``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``).
        center: (3,) face centre in the world [m].
        normal: (3,) outward unit normal.
        edges: (2, 3) the face's two edge directions (unit box axes lying in the face).
        edge_lengths: (2,) full lengths of those edges [m].
    """

    name: str
    center: np.ndarray
    normal: np.ndarray
    edges: np.ndarray
    edge_lengths: np.ndarray

    @property
    def is_top(self) -> bool:
        """Whether this is the box's top face."""
        return self.name == "top"


def _side_name(normal: np.ndarray) -> str:
    k = int(np.argmax(np.abs(normal[:2])))
    return ("+" if normal[k] >= 0 else "-") + "xy"[k]


def box_faces(center: np.ndarray, rotation: np.ndarray, extents: np.ndarray) -> list[BoxFace]:
    """All six faces of an oriented box.

    Args:
        center: (3,) box centre in the world [m].
        rotation: (3, 3) box axes in the world (columns), any order.
        extents: (3,) full box lengths along those axes [m].

    Returns:
        Six faces; the one whose normal points most upward is named ``"top"``, the most downward
        ``"bottom"``, the others by their nearest horizontal world direction.
    """
    center = np.asarray(center, dtype=np.float64)
    rotation = np.asarray(rotation, dtype=np.float64)
    extents = np.asarray(extents, dtype=np.float64)
    raw = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        for sign in (1.0, -1.0):
            normal = sign * rotation[:, axis]
            raw.append(
                (
                    center + 0.5 * extents[axis] * normal,
                    normal,
                    rotation[:, others].T.copy(),
                    extents[others].copy(),
                )
            )
    up = [float(matmul(n, _WORLD_Z)) for _, n, _, _ in raw]
    top, bottom = int(np.argmax(up)), int(np.argmin(up))
    faces = []
    for k, (c, n, e, lengths) in enumerate(raw):
        name = "top" if k == top else "bottom" if k == bottom else _side_name(n)
        faces.append(BoxFace(name, c, n, e, lengths))
    return faces


def _facing(face: BoxFace, position: np.ndarray, cos_min: float) -> bool:
    to_pos = position - face.center
    dist = norm(to_pos)
    return dist > 0.0 and float(matmul(face.normal, to_pos)) / dist > cos_min


def candidate_faces(
    center: np.ndarray,
    rotation: np.ndarray,
    extents: np.ndarray,
    camera_position: np.ndarray,
    robot_position: np.ndarray,
    *,
    small_object_height: float,
    facing_cos_min: float,
    object_height: float | None = None,
) -> list[BoxFace]:
    """The faces the heuristic grasps: the top, and the sides facing the camera or the robot.

    The bottom face and side faces pointing away from both the camera and the robot are dropped.
    Objects whose box is less than ``small_object_height`` tall get the top face only.

    Args:
        center: (3,) box centre [m].
        rotation: (3, 3) box axes (columns) in the world.
        extents: (3,) full box lengths [m].
        camera_position: (3,) camera centre in the world [m].
        robot_position: (3,) robot base position in the world [m].
        small_object_height: Height below which only the top face is used [m].
        facing_cos_min: A side face faces a point when the cosine between its outward normal and
            the direction from its centre to the point exceeds this.
        object_height: The object's height above the table [m] for the small-object rule; None
            uses the box's vertical extent.

    Returns:
        The top face first, then the candidate side faces in box-axis order.
    """
    faces = box_faces(center, rotation, extents)
    top = next(f for f in faces if f.is_top)
    height = object_height
    if height is None:
        height = float(matmul(np.abs(matmul(np.asarray(rotation).T, _WORLD_Z)), extents))
    if height < small_object_height:
        return [top]
    cam = np.asarray(camera_position, dtype=np.float64)
    robot = np.asarray(robot_position, dtype=np.float64)
    sides = [
        f
        for f in faces
        if f.name not in ("top", "bottom")
        and (_facing(f, cam, facing_cos_min) or _facing(f, robot, facing_cos_min))
    ]
    return [top, *sides]


def face_anchor(face: BoxFace, points: np.ndarray) -> np.ndarray:
    """The point on the face plane the palm is placed out from.

    Top face: the face centre. Side face: the cloud point nearest the face centre, moved along the
    normal onto the face plane (so the standoff is measured from the box face, as in the paper,
    while the position along the face follows where the object actually has surface).

    Args:
        face: The face.
        points: (N, 3) segmented object cloud in the world [m]; N >= 1.

    Returns:
        (3,) anchor point [m].
    """
    if face.is_top or len(points) == 0:
        return face.center.copy()
    pts = np.asarray(points, dtype=np.float64)
    nearest = pts[int(np.argmin(np.sum((pts - face.center) ** 2, axis=1)))]
    return nearest - float(matmul(nearest - face.center, face.normal)) * face.normal


def palm_rotation(face: BoxFace) -> np.ndarray:
    """Palm orientation for a grasp on ``face`` (no noise).

    Palm +x (approach) is the inward face normal. Palm +y (thumb side) lies along a box edge: on a
    side face the edge with the larger |z|, pointing up; on the top face the sum of the two
    horizontal edges, each signed toward +x / +y of the world. Palm +z = x × y (fingertips).

    Returns:
        (3, 3) rotation whose columns are the palm x, y, z axes in the world.
    """
    approach = -face.normal
    if face.is_top:
        u, v = face.edges
        # Sign each horizontal edge toward the world axis it is nearest to (x for the first, y
        # for the other) so the thumb, and with it the fingertips, point consistently away from
        # the robot's side of the table.
        k_u = int(np.argmax(np.abs(u[:2])))
        u = u if u[k_u] >= 0 else -u
        v = v if v[1 - k_u] >= 0 else -v
        thumb = u + v
    else:
        k = int(np.argmax(np.abs(face.edges[:, 2])))
        thumb = face.edges[k] * (1.0 if face.edges[k, 2] >= 0 else -1.0)
    thumb = thumb - matmul(thumb, approach) * approach  # exact orthogonality against round-off
    thumb /= norm(thumb)
    fingers = cross3(approach, thumb)
    return np.stack([approach, thumb, fingers], axis=1)
