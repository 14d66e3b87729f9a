"""Real renders: every object of the ``paper`` set, in the MuJoCo scene, through the depth camera.

Checks (issue 5): the segmented cloud's centroid is within 1 cm of the centroid of the visible
surface computed from the mesh (trimesh ray casts through the same pixels), and no table or
robot point is left in the segmentation (MuJoCo's segmentation render names the geom behind each
pixel).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import trimesh

from grasp_type_bench.objects import CoacdParams, load_object, object_set, sample_object_pose
from grasp_type_bench.perception import extract_features, voxel_centers
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.camera import DepthCamera
from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.scene import build_model

pytestmark = [pytest.mark.ycb, pytest.mark.slow]

# Depth renders only the full visual mesh (the collision hulls are in a hidden geom group), so a
# one-hull decomposition is enough here and keeps a cold cache under a second per object.
RENDER_ONLY = CoacdParams(
    threshold=1.0,
    max_convex_hull=1,
    preprocess_resolution=20,
    resolution=100,
    mcts_nodes=1,
    mcts_iterations=1,
    mcts_max_depth=1,
)
MAX_CHECK_RAYS = 1500  # trimesh ray casts are slow: sample the object's pixels on a grid


def _render(object_id: str, ycb_root, seed: int):
    asset = load_object(object_id, ycb_root, coacd_params=RENDER_ONLY)
    model = build_model(asset, arm=True)
    data = mujoco.MjData(model)
    for joint, q in zip(C.ARM_JOINTS, C.ARM_PARK_QPOS, strict=True):
        data.qpos[model.joint(joint).qposadr[0]] = q
    pose = sample_object_pose(
        asset, np.random.default_rng(seed), C.SPAWN_TEST, C.TABLE_TOP_Z, pose_index=0
    )
    adr = model.joint(C.OBJECT_JOINT).qposadr[0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, pose[:3, :3].flatten())
    data.qpos[adr : adr + 7] = [*pose[:3, 3], *quat]
    mujoco.mj_forward(model, data)
    camera = CameraConfig()
    with DepthCamera(model, camera) as depth_camera:
        frame = depth_camera.render(data)
    renderer = mujoco.Renderer(model, camera.height, camera.width)
    try:
        renderer.enable_segmentation_rendering()
        renderer.update_scene(data, camera=C.CAMERA)
        seg = renderer.render().reshape(-1, 2).copy()
    finally:
        renderer.close()
    is_geom = (seg[:, 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (seg[:, 0] >= 0)
    body = np.where(is_geom, model.geom_bodyid[np.clip(seg[:, 0], 0, None)], -1)
    names = np.array([model.body(b).name if b >= 0 else "" for b in range(-1, model.nbody)])
    return asset, pose, frame, names[body + 1]


def _visible_surface(asset, pose, frame, object_pixels: np.ndarray, width: int) -> np.ndarray:
    """Points of the posed mesh hit by rays through a grid of pixels around the object."""
    v, u = np.divmod(object_pixels, width)
    rows = np.arange(v.min() - 2, v.max() + 3)
    cols = np.arange(u.min() - 2, u.max() + 3)
    stride = max(1, math.ceil(math.sqrt(len(rows) * len(cols) / MAX_CHECK_RAYS)))
    vv, uu = np.meshgrid(rows[::stride], cols[::stride], indexing="ij")
    k, cam = frame.intrinsics, frame.camera_pose
    rays = np.stack(
        [(uu.ravel() - k[0, 2]) / k[0, 0], (vv.ravel() - k[1, 2]) / k[1, 1], np.ones(uu.size)], 1
    )
    directions = rays @ cam[:3, :3].T
    mesh = trimesh.Trimesh(
        asset.vertices @ pose[:3, :3].T + pose[:3, 3], asset.faces, process=False
    )
    origins = np.repeat(cam[None, :3, 3], len(directions), axis=0)
    hits, _, _ = mesh.ray.intersects_location(origins, directions, multiple_hits=False)
    return hits


@pytest.mark.parametrize(("seed", "object_id"), list(enumerate(object_set("paper"))))
def test_paper_object_segments_to_its_visible_surface(seed, object_id, ycb_root) -> None:
    asset, pose, frame, pixel_body = _render(object_id, ycb_root, seed)
    features = extract_features(frame.depth, frame.intrinsics, frame.camera_pose)
    # Only object pixels are segmented: no table, no robot, although both are in view.
    assert set(pixel_body[features.pixels].tolist()) == {C.OBJECT_BODY}
    in_view = set(pixel_body.tolist())
    assert C.TABLE_BODY in in_view and any(name.startswith("lbr4") for name in in_view)
    # The table plane is the table top.
    np.testing.assert_allclose(features.table_plane, [0, 0, 1, -C.TABLE_TOP_Z], atol=1e-3)
    # The centroid matches the mesh's visible surface above the 1 cm cut.
    width = frame.depth.shape[1]
    hits = _visible_surface(asset, pose, frame, np.flatnonzero(pixel_body == C.OBJECT_BODY), width)
    above = hits[hits[:, 2] > C.TABLE_TOP_Z + 0.01]
    assert len(above) >= 50
    error = np.linalg.norm(features.points.mean(axis=0) - above.mean(axis=0))
    assert error < 0.01, f"{object_id}: centroid {error * 1e3:.1f} mm from the visible surface's"
    # Every segmented point is on the object: within 2 mm of the posed mesh's surface.
    mesh = trimesh.Trimesh(
        asset.vertices @ pose[:3, :3].T + pose[:3, 3], asset.faces, process=False
    )
    sample = features.points[:: max(1, len(features.points) // 300)]
    _, distance, _ = trimesh.proximity.closest_point(mesh, sample)
    assert distance.max() < 0.002
    # The upright box reaches from the table to the object's top (the top is always in view).
    top = float((asset.vertices @ pose[:3, :3].T + pose[:3, 3])[:, 2].max()) - C.TABLE_TOP_Z
    assert features.table_box.extents[2] == pytest.approx(top, abs=0.005)
    # The grid keeps the table (paper Sec. III-B): where it reaches below the table top, some
    # occupied voxels lie on the table plane.
    heights = voxel_centers(features.frame) @ features.table_plane[:3] + features.table_plane[3]
    on_table = features.grid & (np.abs(heights) < 0.006)
    if heights.min() < -0.01:
        assert on_table.any()
    assert features.grid[heights > 0.01].any()
