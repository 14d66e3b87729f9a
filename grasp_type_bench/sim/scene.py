"""Compose the grasping scene with ``mujoco.MjSpec``: table scene + LBR4 arm + Allegro hand +
one object + the depth camera.

The MJCF pieces live in the shipped ``assets/`` folder (``scenes/table_scene.xml``,
``robots/lbr4.xml``, ``robots/allegro_right.xml``). Two robot variants:

* ``arm=True``: the hand on the LBR4 flange through the mount of :mod:`.mount`;
* ``arm=False`` (floating hand): the hand's mount body has a free joint welded to a mocap body,
  so the hand is moved by setting the mocap pose (soft weld: objects can push back).

Collision filtering (contype/conaffinity bits): static scene 1/7, object 1/7, arm 2/1 (hits the
scene and the object, never itself or the hand), hand 4/5 (hits the scene, the object and its own
other links, never the arm).
"""

from __future__ import annotations

from typing import Protocol

import mujoco
import numpy as np

from grasp_type_bench.errors import ModelCompileError
from grasp_type_bench.paths import asset_path
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.mount import (
    MOUNT_MASS,
    MOUNT_PLATE,
    PALM_IN_MOUNT_POS,
    PALM_IN_MOUNT_QUAT,
)
from grasp_type_bench.sim.physics import DEFAULT_PHYSICS, PhysicsProtocol

__all__ = ["SceneObject", "build_model", "compose_scene"]

#: Collision bits of object geoms (see module docstring).
OBJECT_CONTYPE, OBJECT_CONAFFINITY = 1, 7


class SceneObject(Protocol):
    """What the scene needs from an object (see :class:`grasp_type_bench.objects.ObjectAsset`)."""

    @property
    def object_id(self) -> str:
        """Identifier recorded with results."""

    def add_to_body(self, spec: mujoco.MjSpec, body: mujoco.MjsBody) -> None:
        """Add the object's meshes, geoms and inertial to ``body``."""


def _add_camera(spec: mujoco.MjSpec, camera: CameraConfig) -> None:
    rot = camera.rotation()
    mj_rot = np.stack([rot[:, 0], -rot[:, 1], -rot[:, 2]], axis=1)  # MuJoCo: x right, y up, z back
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mj_rot.flatten())
    spec.worldbody.add_camera(
        name=C.CAMERA, pos=list(camera.position), quat=quat.tolist(), fovy=camera.fovy_deg
    )
    spec.visual.global_.offwidth = max(spec.visual.global_.offwidth, camera.width)
    spec.visual.global_.offheight = max(spec.visual.global_.offheight, camera.height)


def _add_hand(spec: mujoco.MjSpec, parent: mujoco.MjsBody, physics: PhysicsProtocol) -> None:
    mount = parent.add_body(name=C.HAND_ROOT_BODY, gravcomp=1.0)
    mount.add_geom(
        name="hand_mount_plate",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[MOUNT_PLATE[0], MOUNT_PLATE[1], 0.0],
        pos=[0.0, 0.0, MOUNT_PLATE[1]],
        mass=MOUNT_MASS,
        contype=4,
        conaffinity=5,
        group=1,
        rgba=[0.5, 0.5, 0.5, 1.0],
    )
    frame = mount.add_frame(pos=list(PALM_IN_MOUNT_POS), quat=list(PALM_IN_MOUNT_QUAT))
    hand = mujoco.MjSpec.from_file(str(asset_path("robots", "allegro_right.xml")))
    spec.attach(hand, frame=frame, prefix=C.HAND_PREFIX)
    for name in C.HAND_BODIES:
        body = spec.body(name)
        body.gravcomp = 1.0  # the Allegro's own controller compensates gravity
        for geom in body.geoms:
            geom.friction = [physics.hand_friction, *list(geom.friction)[1:]]
    for name in C.FINGERTIP_GEOMS:
        physics.apply_tip_contacts(spec.geom(name))
    spec.add_exclude(bodyname1=C.HAND_ROOT_BODY, bodyname2=C.PALM_BODY)


def _add_arm(spec: mujoco.MjSpec, physics: PhysicsProtocol) -> None:
    arm = mujoco.MjSpec.from_file(str(asset_path("robots", "lbr4.xml")))
    spec.attach(arm, site=spec.site("robot_mount"), prefix=C.ARM_PREFIX)
    _add_hand(spec, spec.body(C.ARM_BODIES[-1]), physics)


def _add_floating_hand(spec: mujoco.MjSpec, physics: PhysicsProtocol) -> None:
    spec.worldbody.add_body(name=C.MOCAP_BODY, mocap=True, pos=[0.4, 0.0, 1.2])
    holder = spec.worldbody.add_body(name="hand_floating_base", pos=[0.4, 0.0, 1.2], gravcomp=1.0)
    holder.add_freejoint(name="hand_free")
    holder.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.01, 0, 0],
        mass=0.1,
        contype=0,
        conaffinity=0,
        group=4,
    )
    _add_hand(spec, holder, physics)
    spec.add_equality(
        type=mujoco.mjtEq.mjEQ_WELD,
        name="hand_weld",
        name1=C.MOCAP_BODY,
        name2="hand_floating_base",
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        solref=list(physics.floating_weld_solref),
        # anchor (3), relative pose (position 3, quaternion 4), torque scale: the weld holds the
        # base's origin on the mocap body's, with the pose it has at qpos0 (zero quaternion)
        data=[*physics.floating_weld_anchor, 0, 0, 0, 0, 0, 0, 0, 1, 0],
    )


def _add_object(spec: mujoco.MjSpec, obj: SceneObject, physics: PhysicsProtocol) -> None:
    body = spec.worldbody.add_body(
        name=C.OBJECT_BODY, pos=[C.TABLE_CENTER_XY[0], C.TABLE_CENTER_XY[1], C.TABLE_TOP_Z + 0.2]
    )
    body.add_freejoint(name=C.OBJECT_JOINT)
    obj.add_to_body(spec, body)
    for geom in body.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = OBJECT_CONTYPE, OBJECT_CONAFFINITY
            physics.apply_object_contacts(geom)


def compose_scene(
    obj: SceneObject | None = None,
    *,
    arm: bool = True,
    physics: PhysicsProtocol = DEFAULT_PHYSICS,
    camera: CameraConfig | None = None,
) -> mujoco.MjSpec:
    """Build the scene's spec (not compiled).

    Args:
        obj: The object to place on the table (a free body named ``object``), or None.
        arm: True for the hand on the LBR4 arm, False for the floating hand.
        physics: Simulator settings.
        camera: Depth camera settings; default :class:`CameraConfig`.
    """
    spec = mujoco.MjSpec.from_file(str(asset_path("scenes", "table_scene.xml")))
    physics.apply_options(spec)
    table = spec.body(C.TABLE_BODY)  # placed from the constants: one source of truth
    table.pos = [C.TABLE_CENTER_XY[0], C.TABLE_CENTER_XY[1], C.TABLE_TOP_Z / 2.0]
    spec.geom(C.TABLE_GEOM).size = [
        C.TABLE_SIZE[0] / 2.0,
        C.TABLE_SIZE[1] / 2.0,
        C.TABLE_TOP_Z / 2.0,
    ]
    physics.apply_table_contacts(spec.geom(C.TABLE_GEOM))
    _add_camera(spec, camera or CameraConfig())
    if arm:
        _add_arm(spec, physics)
    else:
        _add_floating_hand(spec, physics)
    if obj is not None:
        _add_object(spec, obj, physics)
    return spec


def build_model(
    obj: SceneObject | None = None,
    *,
    arm: bool = True,
    physics: PhysicsProtocol = DEFAULT_PHYSICS,
    camera: CameraConfig | None = None,
) -> mujoco.MjModel:
    """Compose and compile the scene (see :func:`compose_scene`)."""
    spec = compose_scene(obj, arm=arm, physics=physics, camera=camera)
    try:
        return spec.compile()
    except ValueError as exc:
        name = getattr(obj, "object_id", None)
        raise ModelCompileError(
            f"MuJoCo could not compile the scene (object {name!r}): {exc}"
        ) from exc
