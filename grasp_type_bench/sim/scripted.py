"""Scripted grasps and placements used by the demo command, the tests and the benchmarks.

The one scripted module: scene-level grasps (from a known centre and size) and, for an env,
placements and actions from its true object pose (not planners: they read the ground truth a
planner never sees). ``grasp_type_bench.envs.scripted`` re-exports the env helpers.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from grasp_type_bench._linalg import matmul, norm
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.executor import GraspExecutor
from grasp_type_bench.sim.physics import DEFAULT_PHYSICS, PhysicsProtocol
from grasp_type_bench.sim.primitives import PrimitiveObject
from grasp_type_bench.sim.scene import build_model

__all__ = [
    "PINCH_PRESHAPE",
    "SCRIPTED_PRESHAPE",
    "calibration_cylinder",
    "palm_quat",
    "pinch_grasp_pose",
    "power_side_action",
    "settled_primitive_scene",
    "side_grasp_pose",
    "top_grasp_pose",
    "upright_pose",
    "world_bounds",
]

#: Preshape of the scripted grasps: fingers slightly flexed, thumb opposed (rad, preshape order).
SCRIPTED_PRESHAPE = np.array([0.0, 0.3, 0.0, 0.3, 0.0, 0.3, 1.396, 0.6])


def palm_quat(approach: np.ndarray, thumb: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of a palm frame with +x = approach and +y = thumb direction."""
    x = np.asarray(approach, dtype=np.float64)
    x = x / norm(x)
    y = np.asarray(thumb, dtype=np.float64)
    y = y - x * np.sum(x * y)
    y = y / norm(y)
    z = np.cross(x, y)
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.stack([x, y, z], axis=1).flatten())
    return np.asarray(q / norm(q))


def side_grasp_pose(
    center: np.ndarray, radius: float, gap: float = 0.01
) -> tuple[np.ndarray, np.ndarray]:
    """Power side grasp from the robot's side (approach +x, thumb up) on an upright cylinder.

    The palm faces the cylinder ``gap`` [m] from its surface at the height of ``center``, shifted
    along the fingers so they wrap around it. Returns (palm pose (7,), preshape (8,)).
    """
    center = np.asarray(center, dtype=np.float64)
    quat = palm_quat(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    # palm +z (fingers) points to world -y: shift the palm to +y so the finger bases pass the axis
    pos = center + np.array([-(radius + gap), 0.045, 0.02])
    return np.concatenate([pos, quat]), SCRIPTED_PRESHAPE.copy()


def top_grasp_pose(
    center: np.ndarray, height: float, standoff: float
) -> tuple[np.ndarray, np.ndarray]:
    """Top-down grasp: palm ``standoff`` [m] above an object of ``height`` centred at ``center``."""
    center = np.asarray(center, dtype=np.float64)
    quat = palm_quat(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
    pos = center + np.array([0.0, 0.0, height / 2.0 + standoff])
    return np.concatenate([pos, quat]), SCRIPTED_PRESHAPE.copy()


#: The calibration cylinder of the demo, tests and physics benchmarks: 7 cm x 20 cm, 0.5 kg.
def calibration_cylinder(mass: float = 0.5) -> PrimitiveObject:
    """The upright test cylinder (diameter 7 cm, height 20 cm) at ``mass`` [kg]."""
    return PrimitiveObject(kind="cylinder", size=(0.035, 0.1), mass=mass)


def settled_primitive_scene(
    obj: PrimitiveObject,
    arm: bool = True,
    xy: tuple[float, float] = (0.6, 0.0),
    physics: PhysicsProtocol = DEFAULT_PHYSICS,
) -> tuple[mujoco.MjModel, mujoco.MjData, GraspExecutor]:
    """Compile a scene with ``obj`` standing at ``xy`` [m] under ``physics``, robot parked and
    hand open, and let it settle for :data:`~grasp_type_bench.sim.constants.SETTLE_TIME`."""
    model = build_model(obj, arm=arm, physics=physics)
    data = mujoco.MjData(model)
    executor = GraspExecutor(model, arm=arm)
    z = C.TABLE_TOP_Z + obj.half_height + 1e-3
    data.joint(C.OBJECT_JOINT).qpos = [xy[0], xy[1], z, 1.0, 0.0, 0.0, 0.0]
    executor.driver.park(data)
    executor.set_hand(data, executor.hand_targets(np.zeros(8)), teleport=True)
    mujoco.mj_step(model, data, nstep=round(C.SETTLE_TIME / model.opt.timestep))
    return model, data, executor


#: Preshape of the scripted pinch: fingers flexed so the tips point at the object, thumb opposed
#: (rad, preshape order).
PINCH_PRESHAPE = np.array([0.0, 0.6, 0.0, 0.6, 0.0, 0.6, 1.3, 0.6])


def pinch_grasp_pose(
    center: np.ndarray, preshape: np.ndarray = PINCH_PRESHAPE, top: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """A fingertip pinch centred on ``center``: from the robot's side (approach +x, thumb up)
    or, with ``top``, from above; the palm placed so that the preshape's pinch point
    (:func:`~grasp_type_bench.sim.pinch.pinch_point_in_palm`) is at ``center``. Returns
    (palm pose (7,), preshape (8,))."""
    from grasp_type_bench.sim.pinch import pinch_point_in_palm
    from grasp_type_bench.sim.poses import quat_to_matrix

    if top:
        quat = palm_quat(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
    else:
        quat = palm_quat(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    pos = np.asarray(center, dtype=np.float64) - matmul(
        quat_to_matrix(quat), pinch_point_in_palm(preshape)
    )
    return np.concatenate([pos, quat]), np.asarray(preshape, dtype=np.float64).copy()


# ---------------------------------------------------------------- an env's object (true pose)
def upright_pose(
    env: Any, object_id: str, xy: tuple[float, float] = (0.6, 0.0), yaw: float = 0.0
) -> np.ndarray:
    """World pose standing the object on its mesh base (mesh z up) at ``xy`` [m], for
    ``reset(options={"object": object_id, "pose": ...})``."""
    asset = env.unwrapped.object_asset(object_id)
    pose = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    pose[:3, 3] = [xy[0], xy[1], C.TABLE_TOP_Z + 0.001 - float(asset.vertices[:, 2].min())]
    return pose


def world_bounds(env: Any, object_id: str, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned world bounds of the object's mesh at ``pose``."""
    verts = matmul(env.unwrapped.object_asset(object_id).vertices, pose[:3, :3].T) + pose[:3, 3]
    return verts.min(axis=0), verts.max(axis=0)


def power_side_action(
    env: Any, info: dict[str, Any], thumb_rotation: float = 0.9
) -> dict[str, Any]:
    """Scripted power side grasp (approach along +x) on the object of ``reset``'s ``info``."""
    lo, hi = world_bounds(env, info["object_id"], np.asarray(info["object_pose"]))
    centre = (lo + hi) / 2.0
    centre[2] = min(centre[2], C.TABLE_TOP_Z + 0.08)
    pose, preshape = side_grasp_pose(centre, radius=(hi - lo)[0] / 2.0, gap=0.01)
    preshape[6] = thumb_rotation
    return {"grasp_type": 1, "palm_pose": pose, "preshape": preshape}
