"""Object frame (principal axes, sign convention) and oriented bounding box."""

from __future__ import annotations

import numpy as np
import pytest
from perception_raycast import Box, box_surface_cloud
from scipy.spatial.transform import Rotation

from grasp_type_bench.perception import (
    ObjectFrame,
    OrientedBox,
    PerceptionInputError,
    object_frame,
    oriented_box,
)
from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.constants import TABLE_CENTER_XY

#: A camera across the table from the robot, looking back along -x (the conventions below are
#: stated for it; they hold for any camera).
CAMERA = np.asarray(CameraConfig(position=(1.3, 0.0, 1.55)).position)
CENTRE = (TABLE_CENTER_XY[0], TABLE_CENTER_XY[1] + 0.05, 0.7)


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))


def _expected_axes(rotation: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """The documented sign convention applied to the true first and second axes."""
    x = rotation[:, 0] * (1 if rotation[:, 0] @ toward >= 0 else -1)
    y = rotation[:, 1]
    if np.cross(x, y) @ toward < 0:
        y = -y
    return np.stack([x, y, np.cross(x, y)], axis=1)


@pytest.mark.parametrize(
    "rpy", [(0, 0, 0), (0, 0, 35), (20, -35, 50), (90, 10, -120), (-60, 75, 5)]
)
def test_box_at_known_pose_gives_its_axes_and_extents(rpy) -> None:
    # Extents in decreasing order: the box axes are the first, second, third principal axes.
    box = Box(CENTRE, (0.16, 0.10, 0.06), rpy)
    cloud = box_surface_cloud(box)
    toward = CAMERA - cloud.mean(axis=0)
    frame = object_frame(cloud, toward)
    expected = _expected_axes(box.rotation, toward)
    for axis in range(3):
        assert _angle_deg(frame.rotation[:, axis], expected[:, axis]) < 2.0
    np.testing.assert_allclose(frame.origin, box.center, atol=1e-3)
    obb = oriented_box(cloud, frame)
    np.testing.assert_allclose(obb.extents, box.extents, atol=5e-3)
    np.testing.assert_allclose(obb.center, box.center, atol=1e-3)
    np.testing.assert_array_equal(obb.rotation, frame.rotation)


def test_sign_convention_on_typical_poses() -> None:
    up = np.array([0.0, 0.0, 1.0])
    # Lying on the table, long axis along world x (toward the camera): z up, x toward camera.
    lying = object_frame(box_surface_cloud(Box(CENTRE, (0.2, 0.1, 0.04))), CAMERA - CENTRE)
    assert _angle_deg(lying.rotation[:, 2], up) < 1e-6
    assert lying.rotation[0, 0] > 0.999
    # Upright (long axis vertical), thin side facing the camera: x up, z toward the camera.
    upright = object_frame(box_surface_cloud(Box(CENTRE, (0.05, 0.1, 0.2))), CAMERA - CENTRE)
    assert _angle_deg(upright.rotation[:, 0], up) < 1e-6
    assert upright.rotation[0, 2] > 0.999


def test_frame_is_right_handed_and_follows_the_reference_on_random_clouds() -> None:
    rng = np.random.default_rng(7)
    for _ in range(100):
        scales = rng.uniform(0.005, 0.1, size=3)
        points = rng.normal(size=(rng.integers(3, 400), 3)) * scales @ Rotation.random(
            random_state=rng
        ).as_matrix().T + rng.uniform(-1, 1, 3)
        toward = rng.normal(size=3)
        rot = object_frame(points, toward).rotation
        np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
        assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(np.cross(rot[:, 0], rot[:, 1]), rot[:, 2], atol=1e-12)
        assert rot[:, 0] @ toward >= 0 and rot[:, 2] @ toward >= 0


def test_yaw_rotated_copy_gives_the_rotated_frame() -> None:
    box = Box(CENTRE, (0.18, 0.09, 0.05), (0, 0, 10))
    cloud = box_surface_cloud(box)
    base = object_frame(cloud, CAMERA - cloud.mean(axis=0))
    for yaw_deg in (-40.0, -15.0, 25.0, 60.0):
        yaw = Rotation.from_euler("z", yaw_deg, degrees=True).as_matrix()
        turned = (cloud - box.center) @ yaw.T + box.center
        frame = object_frame(turned, CAMERA - turned.mean(axis=0))
        np.testing.assert_allclose(frame.rotation, yaw @ base.rotation, atol=1e-9)
        np.testing.assert_allclose(frame.origin, base.origin, atol=1e-12)


def test_frame_equivariant_when_reference_turns_too() -> None:
    rng = np.random.default_rng(1)
    points = rng.normal(size=(500, 3)) * [0.08, 0.04, 0.02]
    toward = np.array([1.0, 0.2, 0.6])
    base = object_frame(points, toward)
    for _ in range(20):
        rot = Rotation.random(random_state=rng).as_matrix()
        frame = object_frame(points @ rot.T, rot @ toward)
        np.testing.assert_allclose(frame.rotation, rot @ base.rotation, atol=1e-9)


def test_frame_matrix_and_point_maps() -> None:
    rot = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]).as_matrix()
    frame = ObjectFrame(np.array([0.5, 0.1, 0.7]), rot)
    mat = frame.matrix
    assert mat.shape == (4, 4)
    np.testing.assert_array_equal(mat[:3, :3], rot)
    np.testing.assert_array_equal(mat[3], [0, 0, 0, 1])
    pts = np.random.default_rng(0).normal(size=(10, 3))
    np.testing.assert_allclose(frame.to_world(frame.to_object(pts)), pts, atol=1e-12)
    homog = np.c_[frame.to_object(pts), np.ones(10)] @ mat.T
    np.testing.assert_allclose(homog[:, :3], pts, atol=1e-12)
    same = ObjectFrame.from_matrix(mat)
    np.testing.assert_array_equal(same.rotation, frame.rotation)
    assert not frame.origin.flags.writeable


def test_invalid_frames_and_inputs_raise() -> None:
    with pytest.raises(PerceptionInputError, match=r"ObjectFrame.rotation must be a right-handed"):
        ObjectFrame(np.zeros(3), np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(PerceptionInputError, match=r"ObjectFrame.origin must be a finite \(3,\)"):
        ObjectFrame(np.array([0.0, np.nan, 0.0]), np.eye(3))
    with pytest.raises(PerceptionInputError, match=r"object_frame needs \(N >= 3, 3\) points"):
        object_frame(np.zeros((2, 3)), np.ones(3))
    with pytest.raises(PerceptionInputError, match="toward must be a finite non-zero"):
        object_frame(np.random.default_rng(0).normal(size=(5, 3)), np.zeros(3))
    with pytest.raises(PerceptionInputError, match=r"OrientedBox.extents must be >= 0"):
        OrientedBox(np.zeros(3), np.eye(3), np.array([0.1, -0.1, 0.1]))


def test_world_aligned_relabels_axes_to_the_nearest_world_axes() -> None:
    rng = np.random.default_rng(11)
    world = np.eye(3)
    for _ in range(300):
        # Mostly boxes near a world-aligned pose (as a box on a table is), some fully random.
        if rng.random() < 0.7:
            perm = rng.permutation(3)
            signs = rng.choice([-1.0, 1.0], 3)
            base = world[:, perm] * signs
            if np.linalg.det(base) < 0:
                base[:, 0] *= -1
            rot = Rotation.from_rotvec(rng.normal(0, 0.3, 3)).as_matrix() @ base
        else:
            rot = Rotation.random(random_state=rng).as_matrix()
        box = OrientedBox(rng.uniform(-1, 1, 3), rot, rng.uniform(0.01, 0.3, 3))
        aligned = box.world_aligned()
        r = aligned.rotation
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)
        assert r[2, 2] >= 0 and r[0, 0] >= 0
        assert r[2, 2] >= np.max(np.abs(rot[2])) - 1e-12  # z: the most vertical box axis
        # Same box: same centre, same set of corners, extents follow their axes.
        np.testing.assert_array_equal(aligned.center, box.center)
        np.testing.assert_allclose(
            np.sort(aligned.corners(), axis=0), np.sort(box.corners(), axis=0), atol=1e-12
        )
        for axis in range(3):
            match = int(np.argmax(np.abs(rot.T @ r[:, axis])))
            assert aligned.extents[axis] == box.extents[match]
        # y also points along world y whenever the box is within 45 deg of world-aligned.
        if np.all(np.max(np.abs(r), axis=1) > np.cos(np.pi / 4)):
            assert r[1, 1] > 0


def test_oriented_box_of_an_axis_aligned_cloud() -> None:
    pts = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.05]])
    frame = ObjectFrame(np.array([0.05, 0.025, 0.0125]), np.eye(3))
    obb = oriented_box(pts, frame)
    np.testing.assert_allclose(obb.extents, [0.2, 0.1, 0.05])
    np.testing.assert_allclose(obb.center, [0.1, 0.05, 0.025])
    corners = obb.corners()
    np.testing.assert_allclose(corners.min(axis=0), [0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(corners.max(axis=0), [0.2, 0.1, 0.05], atol=1e-15)
