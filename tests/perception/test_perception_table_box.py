"""The upright, table-aligned box: exact footprints of rendered boxes, bottom on the table."""

from __future__ import annotations

import numpy as np
import pytest
from perception_raycast import render, resting_box

from grasp_type_bench.perception import PerceptionInputError, extract_features, table_aligned_box
from grasp_type_bench.sim.constants import TABLE_CENTER_XY, TABLE_TOP_Z

CX, CY = TABLE_CENTER_XY
TABLE = np.array([0.0, 0.0, 1.0, -TABLE_TOP_Z])


def _axis_error_deg(found: np.ndarray, true: np.ndarray) -> float:
    return float(np.degrees(np.arccos(min(1.0, abs(float(found @ true))))))


@pytest.mark.parametrize("yaw", [0.0, 20.0, 45.0, 70.0, 135.0])
@pytest.mark.parametrize("extents", [(0.2, 0.1, 0.04), (0.12, 0.06, 0.2), (0.08, 0.05, 0.1)])
def test_rendered_box_gives_its_pose_and_size(extents, yaw) -> None:
    box = resting_box(CX + 0.05, CY - 0.05, extents, yaw)
    scene = render([box])
    f = extract_features(scene.depth, scene.intrinsics, scene.camera_pose)
    tb = f.table_box
    long_axis = box.rotation[:, 0]  # extents[0] > extents[1]: x is the long side
    assert _axis_error_deg(tb.rotation[:, 0], long_axis) < 2.0
    np.testing.assert_allclose(tb.rotation[:, 2], [0, 0, 1], atol=1e-3)
    np.testing.assert_allclose(tb.extents, extents, atol=5e-3)
    np.testing.assert_allclose(tb.center, box.center, atol=3e-3)
    # The bottom face lies on the table; x points toward the camera.
    assert tb.center[2] - tb.extents[2] / 2 == pytest.approx(TABLE_TOP_Z, abs=1e-3)
    assert tb.rotation[:, 0] @ (scene.camera_pose[:3, 3] - tb.center) >= 0
    assert np.linalg.det(tb.rotation) == pytest.approx(1.0, abs=1e-12)


def test_tilted_plane_and_degenerate_clouds() -> None:
    tilt = np.radians(5.0)
    normal = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    plane = np.append(normal, -0.5)
    # A line of points: the hull is degenerate, the 2-D PCA fallback still gives a box.
    line = np.outer(np.linspace(0, 0.1, 20), [0.0, 1.0, 0.0]) + normal * 0.55
    tb = table_aligned_box(line, plane, np.array([1.0, 0.0, 0.5]))
    np.testing.assert_allclose(tb.rotation[:, 2], normal, atol=1e-12)
    np.testing.assert_allclose(tb.extents, [0.1, 0.0, 0.05], atol=1e-9)
    single = table_aligned_box(normal[None] * 0.6, plane, np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(single.extents, [0.0, 0.0, 0.1], atol=1e-9)


def test_bad_inputs() -> None:
    with pytest.raises(PerceptionInputError, match=r"needs \(N >= 1, 3\) points, got \(0, 3\)"):
        table_aligned_box(np.zeros((0, 3)), TABLE, np.ones(3))
    with pytest.raises(PerceptionInputError, match="unit normal pointing up"):
        table_aligned_box(np.zeros((3, 3)), -TABLE, np.ones(3))
