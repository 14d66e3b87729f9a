"""extract_features end to end on analytic depth images."""

from __future__ import annotations

import numpy as np
import pytest
from perception_raycast import render, resting_box
from scipy.spatial.transform import Rotation

from grasp_type_bench.perception import (
    EmptySegmentationError,
    Features,
    PerceptionConfig,
    PerceptionInputError,
    VoxelPCA,
    extract_features,
    palm_pose_to_object_frame,
    palm_pose_to_world,
)
from grasp_type_bench.sim.constants import TABLE_CENTER_XY, TABLE_TOP_Z

CX, CY = TABLE_CENTER_XY


@pytest.fixture(scope="module")
def scenes():
    sizes = [(0.2, 0.1, 0.04), (0.08, 0.06, 0.2), (0.12, 0.12, 0.12), (0.05, 0.03, 0.1)]
    return [
        render([resting_box(CX + 0.1 * (i % 2) - 0.05, CY + 0.08 * i - 0.12, size, 30.0 * i)])
        for i, size in enumerate(sizes)
    ]


def test_features_of_a_box_scene(scenes) -> None:
    scene = scenes[0]
    f = extract_features(scene.depth, scene.intrinsics, scene.camera_pose)
    assert isinstance(f, Features) and f.features is None
    assert f.points.shape[1] == 3 and f.points.dtype == np.float64
    assert len(f.pixels) == len(f.points)
    np.testing.assert_allclose(f.points, scene.points.reshape(-1, 3)[f.pixels], atol=1e-6)
    assert np.all(f.points[:, 2] > TABLE_TOP_Z + 0.01)
    np.testing.assert_allclose(f.frame.origin, f.points.mean(axis=0), atol=1e-12)
    # The lying box: z up (within the visible-surface PCA bias), x toward the camera.
    assert f.frame.rotation[2, 2] > np.cos(np.radians(10))
    assert f.frame.rotation[:, 0] @ (scene.camera_pose[:3, 3] - f.frame.origin) >= 0
    # Box extents: 0.2 x 0.1 in the plane, height above the 1 cm cut (within sampling error).
    np.testing.assert_allclose(np.sort(f.box.extents)[::-1], [0.2, 0.1, 0.03], atol=0.01)
    local = f.frame.to_object(f.points)
    np.testing.assert_allclose(
        local.min(axis=0) + local.max(axis=0), 2 * f.frame.to_object(f.box.center), atol=1e-12
    )
    assert f.grid.shape == (20, 20, 20) and f.grid.dtype == bool
    # The grid holds the box top and the table around the box (paper: table points count).
    assert 100 < f.grid.sum() < 8000


def test_pca_features_and_determinism(scenes) -> None:
    feats = [extract_features(s.depth, s.intrinsics, s.camera_pose) for s in scenes]
    pca = VoxelPCA.fit(np.stack([f.grid for f in feats]), n_components=3)
    again = extract_features(scenes[1].depth, scenes[1].intrinsics, scenes[1].camera_pose, pca=pca)
    assert again.features is not None and again.features.shape == (3,)
    np.testing.assert_array_equal(again.features, pca.transform(feats[1].grid))
    np.testing.assert_array_equal(again.grid, feats[1].grid)
    np.testing.assert_array_equal(again.points, feats[1].points)
    np.testing.assert_array_equal(again.frame.matrix, feats[1].frame.matrix)


def test_pca_grid_shape_must_match(scenes) -> None:
    pca = VoxelPCA.fit(
        np.zeros((4, 10, 10, 10), dtype=bool) | (np.arange(4) > 1)[:, None, None, None], 2
    )
    s = scenes[0]
    with pytest.raises(
        PerceptionInputError,
        match=r"the PCA was fitted on grids of shape \(10, 10, 10\), this config makes \(20, ",
    ):
        extract_features(s.depth, s.intrinsics, s.camera_pose, pca=pca)


def test_grasp_in_the_object_frame_moves_with_the_object() -> None:
    # The same box at two yaws: a palm pose fixed to the box has the same object-frame pose.
    palm_box = np.array([0.0, 0.0, 0.12, 2.5, 0.2, 0.3])
    poses = []
    for yaw in (10.0, 40.0):
        s = render([resting_box(CX, CY, (0.2, 0.08, 0.05), yaw)])
        f = extract_features(s.depth, s.intrinsics, s.camera_pose)
        poses.append((f, palm_pose_to_world(palm_box, f.frame)))
    (f0, w0), (f1, w1) = poses
    # The frame turned with the box: 30 deg about the vertical (the visible-surface PCA tilts it
    # by a few degrees about the horizontal axes, see docs/perception.md).
    turn = Rotation.from_matrix(f1.frame.rotation @ f0.frame.rotation.T).as_rotvec()
    assert np.degrees(turn[2]) == pytest.approx(30.0, abs=3.0)
    assert np.linalg.norm(w0[:3] - w1[:3]) < 0.02  # the palm stays above the box centre
    np.testing.assert_allclose(palm_pose_to_object_frame(w1, f1.frame), palm_box, atol=1e-9)


def test_object_out_of_view_raises() -> None:
    s = render([resting_box(CX, CY + 3.0, (0.1, 0.1, 0.1))])
    with pytest.raises(
        EmptySegmentationError, match="the object may be out of view, occluded or off the table"
    ):
        extract_features(s.depth, s.intrinsics, s.camera_pose)
    with pytest.raises(EmptySegmentationError):
        extract_features(
            s.depth, s.intrinsics, s.camera_pose, config=PerceptionConfig(ransac_backend="sklearn")
        )
