"""A real MuJoCo depth observation of a box on the table, for the learned-planner tests."""

from __future__ import annotations

import mujoco
import numpy as np

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.camera import DepthCamera
from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.scene import compose_scene


def box_observation(
    center_xy: tuple[float, float] = (0.75, 0.05),
    extents: tuple[float, float, float] = (0.06, 0.09, 0.16),
    yaw: float = 0.4,
) -> dict[str, np.ndarray]:
    """Render the scene's depth camera: a static box on the table, the floating hand far away."""
    spec = compose_scene(None, arm=False)
    body = spec.worldbody.add_body(
        name="test_box",
        pos=[center_xy[0], center_xy[1], C.TABLE_TOP_Z + extents[2] / 2],
        quat=[np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)],
    )
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[e / 2 for e in extents])
    model = spec.compile()
    data = mujoco.MjData(model)
    # Move the hand (mocap body, welded to the hand; the weld acts through dynamics, so also
    # place the free base) behind the robot's origin, out of the camera's view.
    data.mocap_pos[0] = [-1.5, 0.0, 0.3]
    base = model.body("hand_floating_base")
    if base.jntnum[0] > 0:
        data.qpos[model.jnt_qposadr[base.jntadr[0]] : model.jnt_qposadr[base.jntadr[0]] + 3] = [
            -1.5,
            0.0,
            0.3,
        ]
    mujoco.mj_forward(model, data)
    camera = DepthCamera(model, CameraConfig())
    try:
        frame = camera.render(data)
    finally:
        camera.close()
    return {"depth": frame.depth, "intrinsics": frame.intrinsics, "camera_pose": frame.camera_pose}
