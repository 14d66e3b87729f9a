"""Back-projection: exact against analytic ray casts, invalid depth dropped, rays cached."""

from __future__ import annotations

import numpy as np
import pytest
from perception_raycast import NOTHING, render, resting_box

from grasp_type_bench.perception import PerceptionInputError, backproject, camera_rays
from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.constants import TABLE_CENTER_XY


@pytest.fixture(scope="module")
def scene():
    return render([resting_box(*TABLE_CENTER_XY, (0.1, 0.07, 0.15), yaw_deg=10.0)])


def test_points_match_the_ray_cast_hits(scene) -> None:
    points, pixels = backproject(scene.depth, scene.intrinsics, scene.camera_pose)
    hit = scene.labels.ravel() != NOTHING
    assert np.array_equal(pixels, np.flatnonzero(hit))
    assert points.shape == (hit.sum(), 3) and points.dtype == np.float64
    exact = scene.points.reshape(-1, 3)[pixels]
    # float32 depth: relative error ~2^-24 of the range (<= 4.5 m).
    assert np.max(np.linalg.norm(points - exact, axis=1)) < 1e-6
    assert np.all(scene.depth[scene.labels == NOTHING] == 0)


def test_known_pixel_back_projects_to_the_documented_formula() -> None:
    cam = CameraConfig()
    k = cam.intrinsics
    depth = np.zeros((cam.height, cam.width), np.float32)
    u, v, z = 100, 300, 1.25
    depth[v, u] = z
    points, pixels = backproject(depth, k, cam.pose())
    assert pixels.tolist() == [v * cam.width + u]
    cam_point = np.array([(u - k[0, 2]) * z / k[0, 0], (v - k[1, 2]) * z / k[1, 1], z])
    expected = cam.pose()[:3, :3] @ cam_point + cam.pose()[:3, 3]
    np.testing.assert_allclose(points[0], expected, atol=1e-12)


def test_invalid_depth_is_dropped(scene) -> None:
    depth = scene.depth.copy()
    depth[0, :4] = [0.0, np.nan, np.inf, -1.0]
    points, pixels = backproject(depth, scene.intrinsics, scene.camera_pose)
    assert not set(range(4)) & set(pixels.tolist())
    assert len(points) == np.count_nonzero(scene.labels) - 4 + np.count_nonzero(
        scene.labels[0, :4] == NOTHING
    )
    assert np.all(np.isfinite(points))


def test_rays_are_cached_per_intrinsics_and_shape(scene) -> None:
    shape = scene.depth.shape
    first = camera_rays(scene.intrinsics, shape)
    assert camera_rays(scene.intrinsics.copy(), shape) is first
    assert camera_rays(scene.intrinsics, (shape[0] // 2, shape[1] // 2)) is not first
    assert not first.flags.writeable
    np.testing.assert_array_equal(first[:, 2], 1.0)


@pytest.mark.parametrize(
    ("depth", "k", "pose", "message"),
    [
        (
            np.zeros((4, 4, 1), np.float32),
            np.eye(3),
            np.eye(4),
            r"depth must be a non-empty \(H, W\) array \[m\], got \(4, 4, 1\)",
        ),
        (np.zeros((4, 4), np.int32), np.eye(3), np.eye(4), "depth must be a float array"),
        (
            np.zeros((4, 4), np.float32),
            np.eye(2),
            np.eye(4),
            r"intrinsics must be a finite \(3, 3\) matrix, got \(2, 2\)",
        ),
        (np.zeros((4, 4), np.float32), -np.eye(3), np.eye(4), "with fx, fy > 0"),
        (
            np.zeros((4, 4), np.float32),
            np.eye(3),
            2 * np.eye(4),
            r"camera_pose\[:3, :3\] must be a rotation",
        ),
    ],
)
def test_malformed_inputs_raise(depth, k, pose, message) -> None:
    with pytest.raises(PerceptionInputError, match=message):
        backproject(depth, k, pose)
