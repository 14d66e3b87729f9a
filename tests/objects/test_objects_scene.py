"""Every object of every set compiles into the scene, rests on the table and renders where it is.

Paper objects load with the default decomposition through the default cache (warm after the first
run); ycb-train objects use cheap CoACD parameters to keep a cold run short (their hull quality is
not what is tested here).
"""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest
from objects_helpers import CHEAP

from grasp_type_bench.objects import (
    OBJECT_SETS,
    ObjectAsset,
    get_entry,
    load_object,
    sample_object_pose,
)
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.camera import DepthCamera
from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.scene import build_model

ALL = [(s, i) for s, ids in OBJECT_SETS.items() for i in ids]
REGION = ((C.TABLE_CENTER_XY[0] - 0.1, C.TABLE_CENTER_XY[0] + 0.1), (-0.1, 0.1))


def _load(set_name: str, object_id: str) -> ObjectAsset:
    if get_entry(object_id).source == "ycb" and not os.environ.get("GRASP_TYPE_BENCH_YCB"):
        pytest.skip("needs the YCB data root: export GRASP_TYPE_BENCH_YCB=/path/to/ycb")
    return load_object(object_id, coacd_params=CHEAP if set_name == "ycb-train" else None)


@pytest.fixture(scope="module")
def background() -> np.ndarray:
    """Depth of the scene without an object."""
    model = build_model(None, arm=False)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with DepthCamera(model, CameraConfig()) as cam:
        return cam.render(data).depth


def _hull_points_world(model: mujoco.MjModel, data: mujoco.MjData, body: int) -> np.ndarray:
    points = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == body and model.geom_contype[g]:
            mesh = model.geom_dataid[g]
            start, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            local = model.mesh_vert[start : start + n]
            points.append(data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T)
    return np.vstack(points)


@pytest.mark.parametrize(("set_name", "object_id"), ALL, ids=[f"{s}:{i}" for s, i in ALL])
def test_object_compiles_rests_and_renders(
    set_name: str, object_id: str, background: np.ndarray
) -> None:
    asset = _load(set_name, object_id)
    model = build_model(asset, arm=False)
    data = mujoco.MjData(model)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, C.OBJECT_BODY)
    assert model.body_mass[body] == pytest.approx(asset.mass)
    pose = sample_object_pose(asset, np.random.default_rng(0), REGION, C.TABLE_TOP_Z, pose_index=0)
    qadr = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, C.OBJECT_JOINT)]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, pose[:3, :3].ravel())
    data.qpos[qadr : qadr + 7] = [*pose[:3, 3], *quat]
    mujoco.mj_forward(model, data)

    # The resting pose touches the table without penetrating it (hulls as compiled by MuJoCo).
    assert _hull_points_world(model, data, body)[:, 2].min() == pytest.approx(
        C.TABLE_TOP_Z, abs=2e-4
    )
    # The body frame is the mesh frame: the compiled centre of mass is where the pose puts it.
    assert data.xipos[body] == pytest.approx(
        pose[:3, :3] @ asset.center_of_mass + pose[:3, 3], abs=1e-6
    )

    # Depth: the pixels the object changes lie inside the projection of its mesh at that pose.
    with DepthCamera(model, CameraConfig()) as cam:
        frame = cam.render(data)
    world = asset.vertices @ pose[:3, :3].T + pose[:3, 3]
    cam_pts = (world - frame.camera_pose[:3, 3]) @ frame.camera_pose[:3, :3]
    uv = cam_pts[:, :2] / cam_pts[:, 2:] * np.diag(frame.intrinsics)[:2] + frame.intrinsics[:2, 2]
    changed = np.abs(frame.depth - background) > 0.002
    v, u = np.nonzero(changed)
    assert len(u) >= 20, f"{object_id} is not visible in the depth image"
    lo, hi = uv.min(axis=0) - 2.0, uv.max(axis=0) + 2.0
    inside = (u >= lo[0]) & (u <= hi[0]) & (v >= lo[1]) & (v <= hi[1])
    assert inside.mean() > 0.98, f"{object_id}: depth change outside its projected footprint"
    assert (u.max() - u.min()) > 0.6 * (hi[0] - lo[0] - 4.0)
    seen = frame.depth[changed]
    assert seen.min() >= cam_pts[:, 2].min() - 0.002 and seen.min() <= cam_pts[:, 2].max()

    # Rest: after 1 s of simulation the object has moved less than 5 mm.
    start = data.xipos[body].copy()
    mujoco.mj_step(model, data, nstep=round(1.0 / model.opt.timestep))
    moved = np.linalg.norm(data.xipos[body] - start)
    assert moved < 0.005, f"{object_id} moved {1000 * moved:.1f} mm in 1 s from its resting pose"
