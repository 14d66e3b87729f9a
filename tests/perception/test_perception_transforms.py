"""World <-> object-frame palm poses and the 14-D configuration theta."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_type_bench.perception import (
    ObjectFrame,
    PerceptionInputError,
    palm_pose_to_object_frame,
    palm_pose_to_world,
    theta_from_world,
    theta_to_world,
)


def _frame(rng) -> ObjectFrame:
    return ObjectFrame(rng.uniform(-1, 1, 3), Rotation.random(random_state=rng).as_matrix())


def _poses(rng, n):
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    quat[quat[:, 0] < 0] *= -1
    return np.column_stack([rng.uniform(-1, 1, (n, 3)), quat])


def test_world_object_round_trip_is_exact() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        frame = _frame(rng)
        poses = _poses(rng, 50)
        local = palm_pose_to_object_frame(poses, frame)
        back = palm_pose_to_world(local, frame)
        np.testing.assert_allclose(back, poses, atol=1e-9, rtol=0)
        # And object -> world -> object.
        again = palm_pose_to_object_frame(back, frame)
        np.testing.assert_allclose(again, local, atol=1e-9, rtol=0)
        for single in range(3):
            np.testing.assert_allclose(
                palm_pose_to_world(palm_pose_to_object_frame(poses[single], frame), frame),
                poses[single],
                atol=1e-9,
                rtol=0,
            )


def test_known_example() -> None:
    # Frame: origin (1, 2, 3), rotated 90 deg about world z (object x = world y).
    frame = ObjectFrame(
        np.array([1.0, 2.0, 3.0]), Rotation.from_euler("z", 90, degrees=True).as_matrix()
    )
    # A palm at world (1, 3, 3) with the world orientation -> object (1, 0, 0), yaw -90 deg.
    pose6 = palm_pose_to_object_frame(np.array([1.0, 3.0, 3.0, 1.0, 0.0, 0.0, 0.0]), frame)
    np.testing.assert_allclose(pose6, [1.0, 0.0, 0.0, 0.0, 0.0, -np.pi / 2], atol=1e-12)
    # The documented Euler convention: Rotation.from_euler("xyz", rpy) (extrinsic).
    rpy = np.array([0.3, -0.4, 1.2])
    world = palm_pose_to_world(np.r_[0.0, 0.0, 0.0, rpy], frame)
    expected = Rotation.from_matrix(frame.rotation) * Rotation.from_euler("xyz", rpy)
    wxyz = world[3:]
    assert wxyz[0] >= 0
    assert Rotation.from_quat(wxyz[[1, 2, 3, 0]]).approx_equal(expected, atol=1e-12)
    np.testing.assert_allclose(world[:3], frame.origin)


def test_theta_helpers() -> None:
    rng = np.random.default_rng(5)
    frame = _frame(rng)
    poses = _poses(rng, 7)
    preshape = rng.uniform(-0.5, 1.5, (7, 8))
    theta = theta_from_world(poses, preshape, frame)
    assert theta.shape == (7, 14)
    np.testing.assert_array_equal(theta[:, 6:], preshape)
    np.testing.assert_array_equal(theta[:, :6], palm_pose_to_object_frame(poses, frame))
    palm, joints = theta_to_world(theta, frame)
    np.testing.assert_allclose(palm, poses, atol=1e-9, rtol=0)
    np.testing.assert_array_equal(joints, preshape)
    one = theta_from_world(poses[0], preshape[0], frame)
    assert one.shape == (14,)
    palm1, joints1 = theta_to_world(one, frame)
    assert palm1.shape == (7,) and joints1.shape == (8,)
    np.testing.assert_allclose(palm1, poses[0], atol=1e-9, rtol=0)


def test_bad_inputs_raise() -> None:
    frame = ObjectFrame(np.zeros(3), np.eye(3))
    with pytest.raises(
        PerceptionInputError, match=r"palm_pose_world must be \(7,\) or \(N, 7\), got \(6,\)"
    ):
        palm_pose_to_object_frame(np.zeros(6), frame)
    with pytest.raises(PerceptionInputError, match="palm_pose_world has a zero quaternion"):
        palm_pose_to_object_frame(np.zeros(7), frame)
    with pytest.raises(PerceptionInputError, match="pose6_object must be finite"):
        palm_pose_to_world(np.array([0, 0, np.nan, 0, 0, 0]), frame)
    with pytest.raises(PerceptionInputError, match=r"preshape must be \(8,\) or \(N, 8\)"):
        theta_from_world(np.array([0, 0, 0, 1, 0, 0, 0.0]), np.zeros(7), frame)
    with pytest.raises(PerceptionInputError, match="same batch size, got 2 and 3"):
        theta_from_world(np.tile([0, 0, 0, 1, 0, 0, 0.0], (2, 1)), np.zeros((3, 8)), frame)
    with pytest.raises(PerceptionInputError, match=r"theta must be \(14,\) or \(N, 14\)"):
        theta_to_world(np.zeros(13), frame)
