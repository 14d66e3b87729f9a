"""Segmentation: RANSAC table plane, object = points > 1 cm above it inside the workspace."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from perception_raycast import TABLE, Box, render, resting_box

from grasp_type_bench.errors import SegmentationError
from grasp_type_bench.perception import (
    EmptySegmentationError,
    PerceptionConfig,
    TablePlaneNotFoundError,
    backproject,
    default_workspace,
    fit_table_plane,
    segment_object,
)
from grasp_type_bench.sim.constants import TABLE_CENTER_XY, TABLE_SIZE, TABLE_TOP_Z

OBJECT = 3  # label of the first box
CX, CY = TABLE_CENTER_XY
NEAR_EDGE, SIDE_EDGE = CX - TABLE_SIZE[0] / 2, CY + TABLE_SIZE[1] / 2
# A tall "robot" column just off the table's robot-side edge (the base is at x = 0), reaching
# 0.6 m above the table top, and a box on the floor beside the table.
CLUTTER = [
    Box((NEAR_EDGE - 0.1, 0.2, 0.6), (0.15, 0.15, 1.2)),
    Box((CX, SIDE_EDGE + 0.15, 0.1), (0.2, 0.2, 0.2)),
]


def _cloud(boxes, **kw):
    scene = render(boxes, **kw)
    points, pixels = backproject(scene.depth, scene.intrinsics, scene.camera_pose)
    return scene, points, pixels


@pytest.fixture(scope="module")
def box_scene():
    return _cloud([resting_box(CX + 0.05, CY - 0.1, (0.12, 0.07, 0.18), yaw_deg=25.0), *CLUTTER])


def test_default_workspace_is_the_table_shrunk_by_a_margin() -> None:
    low, high = default_workspace()
    assert low[2] < TABLE_TOP_Z < high[2] == pytest.approx(TABLE_TOP_Z + 0.5)
    for axis in (0, 1):
        half = TABLE_SIZE[axis] / 2
        assert TABLE_CENTER_XY[axis] - half < low[axis] < TABLE_CENTER_XY[axis] - half + 0.05
        assert TABLE_CENTER_XY[axis] + half - 0.05 < high[axis] < TABLE_CENTER_XY[axis] + half
    assert low[0] > 0.0  # the robot base (x = 0) is outside


@pytest.mark.parametrize("backend", ["numpy", "sklearn"])
def test_object_is_exactly_the_box_pixels_above_one_cm(box_scene, backend) -> None:
    scene, points, pixels = box_scene
    config = PerceptionConfig(ransac_backend=backend)
    seg = segment_object(points, config)
    exact = scene.points.reshape(-1, 3)
    labels = scene.labels.ravel()
    expected = np.flatnonzero((labels == OBJECT) & (exact[:, 2] > TABLE_TOP_Z + 0.01))
    assert len(expected) > 500
    assert np.array_equal(pixels[seg.object_index], expected)
    np.testing.assert_array_equal(seg.object_points, points[seg.object_index])
    # No clutter (robot column, floor box) and no table point leaks in.
    assert set(labels[pixels[seg.object_index]].tolist()) == {OBJECT}
    # The table plane is z = TABLE_TOP_Z with its normal up.
    np.testing.assert_allclose(seg.table_plane, [0, 0, 1, -TABLE_TOP_Z], atol=1e-4)
    assert seg.table_plane[2] > 0
    assert np.linalg.norm(seg.table_plane[:3]) == pytest.approx(1.0, abs=1e-12)
    # The workspace holds the table and the object, none of the clutter.
    ws_labels = set(labels[pixels[seg.workspace_index]].tolist())
    assert ws_labels == {TABLE, OBJECT}


def test_ransac_is_seeded(box_scene) -> None:
    _, points, _ = box_scene
    ws = points[points[:, 2] > TABLE_TOP_Z - 0.02]
    config = PerceptionConfig()
    first, n_first = fit_table_plane(ws, config)
    again, n_again = fit_table_plane(ws, config)
    assert np.array_equal(first, again) and n_first == n_again


def test_tilted_table_plane_is_found() -> None:
    # A cloud on a 10 deg tilted plane plus an object blob: RANSAC recovers the plane.
    rng = np.random.default_rng(3)
    xy = rng.uniform(-0.3, 0.3, size=(8000, 2))
    normal = np.array([np.sin(np.radians(10.0)), 0.0, np.cos(np.radians(10.0))])
    z = TABLE_TOP_Z - (normal[0] * xy[:, 0]) / normal[2]
    blob = rng.normal([0.0, 0.0, TABLE_TOP_Z + 0.1], 0.02, size=(2000, 3))
    plane, inliers = fit_table_plane(
        np.vstack([np.column_stack([xy, z]), blob]), PerceptionConfig()
    )
    np.testing.assert_allclose(plane[:3], normal, atol=1e-9)
    assert plane[3] == pytest.approx(-normal[2] * TABLE_TOP_Z, abs=1e-9)
    assert inliers > 0.7 * PerceptionConfig().ransac_sample_size


def test_empty_table_raises_a_clear_typed_error() -> None:
    _, points, _ = _cloud(CLUTTER)
    with pytest.raises(EmptySegmentationError) as info:
        segment_object(points, PerceptionConfig())
    assert isinstance(info.value, SegmentationError)
    message = str(info.value)
    assert message.startswith("segmented 0 object points (more than 0.01 m above the table")
    assert "need at least 50: the object may be out of view, occluded or off the table" in message


def test_object_too_small_to_count_raises() -> None:
    _, points, _ = _cloud([resting_box(CX, CY, (0.02, 0.02, 0.02))])
    n = segment_object(points, PerceptionConfig(min_object_points=1)).object_index.size
    assert 0 < n < 50
    with pytest.raises(EmptySegmentationError, match=f"segmented {n} object points"):
        segment_object(points, PerceptionConfig())


def test_no_table_in_view_raises() -> None:
    _, points, _ = _cloud(CLUTTER, table=False)
    config = PerceptionConfig(workspace_low=(0.4, -0.3, 0.57), workspace_high=(0.9, 0.3, 1.0))
    message = (
        r"found 0 points inside the workspace box \(0.400, -0.300, 0.570\)\.\.\.\(0.900, 0.300, "
        r"1.000\) \[m\], need at least 200 to fit the table plane: the camera may not see the table"
    )
    with pytest.raises(TablePlaneNotFoundError, match=message):
        segment_object(points, config)


def test_no_horizontal_plane_raises() -> None:
    rng = np.random.default_rng(0)
    wall = np.column_stack(
        [np.full(3000, CX), rng.uniform(-0.3, 0.3, 3000), rng.uniform(0.6, 1.0, 3000)]
    )
    with pytest.raises(TablePlaneNotFoundError, match=r"no plane within 20.0 deg of world up"):
        fit_table_plane(wall, PerceptionConfig())


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        (
            "min_height",
            -0.01,
            "PerceptionConfig.min_height must be a finite number >= 0.0, got -0.01",
        ),
        (
            "ransac_backend",
            "open3d",
            "ransac_backend must be one of ['numpy', 'sklearn'], got 'open3d'",
        ),
        (
            "ransac_iterations",
            0,
            "PerceptionConfig.ransac_iterations must be an integer >= 1, got 0",
        ),
        (
            "workspace_low",
            (0.0, 0.0),
            "workspace_low must be three finite numbers [m], got (0.0, 0.0)",
        ),
        (
            "workspace_high",
            (0.0, 0.0, 0.0),
            "workspace_low must be below workspace_high on every axis",
        ),
        ("max_table_tilt_deg", 90.0, "max_table_tilt_deg must be below 90 [deg], got 90.0"),
        ("voxel_size", 0, "voxel_size must be a finite number > 0.0, got 0"),
    ],
)
def test_config_is_validated(field, value, message) -> None:
    with pytest.raises(ValueError) as info:
        PerceptionConfig(**{field: value})
    assert message in str(info.value)


def test_config_is_frozen_and_json_friendly() -> None:
    # A list (e.g. from JSON) is normalised to a tuple.
    config = PerceptionConfig(workspace_low=[0.5, -0.4, 0.57])  # type: ignore[arg-type]
    assert config.workspace_low == (0.5, -0.4, 0.57)
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.min_height = 0.02  # type: ignore[misc]
    assert all(isinstance(v, (int, float, str, tuple)) for v in dataclasses.asdict(config).values())


def test_small_cloud_in_pixel_order_still_finds_the_table() -> None:
    # Fewer points than the subsample, the object's points first (as when it fills the top of
    # the image): the sample is shuffled before hypotheses are scored.
    rng = np.random.default_rng(4)
    blob = rng.normal([CX, CY, TABLE_TOP_Z + 0.1], 0.03, size=(1500, 3))
    blob[:, 2] = np.maximum(blob[:, 2], TABLE_TOP_Z + 0.02)  # clear of the inlier band
    table = np.column_stack(
        [
            rng.uniform(CX - 0.2, CX + 0.2, 1500),
            rng.uniform(-0.3, 0.3, 1500),
            np.full(1500, TABLE_TOP_Z),
        ]
    )
    plane, inliers = fit_table_plane(np.vstack([blob, table]), PerceptionConfig())
    np.testing.assert_allclose(plane, [0, 0, 1, -TABLE_TOP_Z], atol=1e-9)
    assert inliers >= 1500


@pytest.mark.parametrize("seed", range(5))
def test_least_squares_refinement_fits_a_noisy_table_closely(seed: int) -> None:
    # A table seen with 2 mm depth noise: a three-point hypothesis is off by up to ~0.1 deg and
    # ~0.7 mm; the two orthogonal least-squares refits on its inliers recover the plane.
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.3, 0.3, size=(6000, 2)) + np.array([CX, CY])
    cloud = np.column_stack([xy, TABLE_TOP_Z + rng.normal(0.0, 0.002, 6000)])
    plane, _ = fit_table_plane(cloud, PerceptionConfig())
    tilt = np.degrees(np.arccos(min(1.0, plane[2])))
    assert tilt < 0.03
    height_at_centre = -(plane[3] + plane[0] * CX + plane[1] * CY) / plane[2]
    assert abs(height_at_centre - TABLE_TOP_Z) < 0.2e-3


def test_a_larger_steep_surface_is_not_taken_for_the_table() -> None:
    # A 40 deg ramp with twice the table's points: only near-horizontal hypotheses compete, so
    # the table wins (without the tilt filter the ramp would, and the fit would be refused).
    rng = np.random.default_rng(5)
    table = np.column_stack(
        [
            rng.uniform(CX - 0.3, CX + 0.3, 3000),
            rng.uniform(CY - 0.3, CY + 0.3, 3000),
            np.full(3000, TABLE_TOP_Z),
        ]
    )
    u, v = rng.uniform(0.0, 0.4, 6000), rng.uniform(-0.3, 0.3, 6000)
    slope = np.radians(40.0)
    ramp = np.column_stack([CX + u * np.cos(slope), CY + v, TABLE_TOP_Z + 0.05 + u * np.sin(slope)])
    plane, inliers = fit_table_plane(np.vstack([ramp, table]), PerceptionConfig())
    np.testing.assert_allclose(plane, [0, 0, 1, -TABLE_TOP_Z], atol=1e-9)
    assert inliers > 0.2 * PerceptionConfig().ransac_sample_size
