"""Box-face geometry of the heuristic: candidate faces, palm anchor and palm orientation."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from grasp_type_bench.planners.faces import (
    box_faces,
    candidate_faces,
    face_anchor,
    palm_rotation,
)

CAMERA = np.array([1.85, 0.0, 1.3])
ROBOT = np.zeros(3)


def _box(yaw_deg: float = 0.0, extents=(0.06, 0.08, 0.15), center=(0.75, 0.0, 0.665)):
    rot = Rotation.from_euler("z", yaw_deg, degrees=True).as_matrix()
    return np.array(center, float), rot, np.array(extents, float)


def _candidates(yaw_deg=0.0, extents=(0.06, 0.08, 0.15), center=(0.75, 0.0, 0.665)):
    c, r, e = _box(yaw_deg, extents, center)
    return candidate_faces(c, r, e, CAMERA, ROBOT, small_object_height=0.03, facing_cos_min=0.1)


def test_box_faces_are_outward_and_named() -> None:
    c, r, e = _box()
    faces = box_faces(c, r, e)
    assert sorted(f.name for f in faces) == ["+x", "+y", "-x", "-y", "bottom", "top"]
    for f in faces:
        assert np.isclose(np.linalg.norm(f.normal), 1.0)
        # The face centre lies half an extent out along the normal.
        assert (f.center - c) @ f.normal > 0.0
        assert np.allclose(f.edges @ f.normal, 0.0)
    top = next(f for f in faces if f.is_top)
    assert np.allclose(top.center, [0.75, 0.0, 0.74])
    assert sorted(top.edge_lengths.tolist()) == [0.06, 0.08]


def test_axis_aligned_box_centred_on_the_camera_axis() -> None:
    # ±y faces are seen edge-on by the camera and face away from the robot: dropped.
    assert [f.name for f in _candidates()] == ["top", "+x", "-x"]


def test_offset_box_adds_the_side_facing_the_centre_line() -> None:
    # A box at y = +0.3: its -y face looks toward the camera (at y = 0) and the robot.
    names = [f.name for f in _candidates(center=(0.75, 0.3, 0.665))]
    assert names == ["top", "+x", "-x", "-y"]


def test_bottom_face_is_never_a_candidate() -> None:
    for yaw in (0.0, 30.0, 60.0, 120.0):
        assert "bottom" not in [f.name for f in _candidates(yaw)]


def test_small_object_gets_the_top_face_only() -> None:
    faces = _candidates(extents=(0.1, 0.1, 0.025), center=(0.75, 0.0, 0.6025))
    assert [f.name for f in faces] == ["top"]
    faces = _candidates(extents=(0.1, 0.1, 0.035), center=(0.75, 0.0, 0.6075))
    assert len(faces) > 1


def test_side_palm_axes_follow_the_paper_rule() -> None:
    for yaw in (0.0, 25.0, 70.0):
        for face in _candidates(yaw)[1:]:
            rot = palm_rotation(face)
            assert np.allclose(rot.T @ rot, np.eye(3), atol=1e-12)
            assert np.isclose(np.linalg.det(rot), 1.0)
            assert np.allclose(rot[:, 0], -face.normal)  # palm +x into the face
            # Thumb (+y) along the box's vertical edge, pointing up.
            assert np.allclose(rot[:, 1], [0.0, 0.0, 1.0], atol=1e-12)


def test_top_palm_thumb_is_the_sum_of_the_horizontal_edges() -> None:
    top = _candidates(25.0)[0]
    rot = palm_rotation(top)
    assert np.allclose(rot[:, 0], [0.0, 0.0, -1.0])  # approach straight down
    u = Rotation.from_euler("z", 25.0, degrees=True).as_matrix()
    expected = (u[:, 0] + u[:, 1]) / np.linalg.norm(u[:, 0] + u[:, 1])
    assert np.allclose(rot[:, 1], expected, atol=1e-12)
    # The fingertips (+z) point away from the robot (positive x).
    assert rot[0, 2] > 0.0


def test_top_thumb_sign_does_not_depend_on_the_box_axis_signs() -> None:
    c, r, e = _box(25.0)
    flipped = r * np.array([-1.0, -1.0, 1.0])  # same box, x and y axes negated
    a = palm_rotation(next(f for f in box_faces(c, r, e) if f.is_top))
    b = palm_rotation(next(f for f in box_faces(c, flipped, e) if f.is_top))
    assert np.allclose(a, b)


def test_side_anchor_is_the_nearest_point_moved_onto_the_face_plane() -> None:
    face = next(f for f in _candidates() if f.name == "+x")
    points = np.array([[0.77, 0.01, 0.70], [0.70, 0.0, 0.6], [0.0, 0.0, 0.0]])
    anchor = face_anchor(face, points)
    assert np.allclose(anchor, [0.78, 0.01, 0.70])  # x moved to the +x face plane (0.75 + 0.03)


def test_top_anchor_is_the_face_centre() -> None:
    top = _candidates()[0]
    assert np.allclose(face_anchor(top, np.array([[0.7, 0.0, 0.7]])), top.center)


def test_diagonal_box_offers_all_four_sides() -> None:
    # At 45° yaw two sides face the camera and two face the robot.
    faces = _candidates(45.0)
    assert len(faces) == 5
    assert faces[0].name == "top"
    normals = np.array([f.normal for f in faces[1:]])
    assert np.allclose(np.sort(np.abs(normals[:, :2]), axis=0), np.sqrt(0.5))


def test_facing_threshold_drops_grazing_faces() -> None:
    c, r, e = _box(5.0)
    kw = {"small_object_height": 0.03}
    loose = candidate_faces(c, r, e, CAMERA, ROBOT, facing_cos_min=-0.5, **kw)
    strict = candidate_faces(c, r, e, CAMERA, ROBOT, facing_cos_min=0.1, **kw)
    assert len(loose) == 5  # every side "faces" something at cos > -0.5
    assert [f.name for f in strict] == ["top", "+x", "-x"]
