"""Names of every model element used from Python, and the robot's fixed numbers.

Env logic has no string literals for model names: it imports them from here.

Allegro joint order (docs/method.md §5): index 0-3, middle 4-7, ring 8-11, thumb 12-15. Within a
finger ``j0`` is the base (abduction) joint, ``j1`` MCP, ``j2`` PIP, ``j3`` DIP flexion; for the
thumb ``j0`` (joint 12) is rotation/opposition, ``j1`` (13) abduction, ``j2`` (14) MCP, ``j3`` (15)
IP flexion.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np

__all__ = [
    "ARM_ACTUATORS",
    "ARM_BODIES",
    "ARM_HOME_QPOS",
    "ARM_JOINTS",
    "ARM_PARK_QPOS",
    "ARM_PREFIX",
    "CAMERA",
    "DISTAL_BODIES",
    "FINGERS",
    "FINGERTIP_GEOMS",
    "FINGERTIP_SITES",
    "FLANGE_SITE",
    "HAND_ACTUATORS",
    "HAND_BODIES",
    "HAND_JOINTS",
    "HAND_JOINT_LIMITS",
    "HAND_PREFIX",
    "HAND_ROOT_BODY",
    "MOCAP_BODY",
    "OBJECT_BODY",
    "OBJECT_JOINT",
    "PALM_BODY",
    "PALM_SITE",
    "PRESHAPE_INDICES",
    "PRESHAPE_LIMITS",
    "PRESHAPE_PLANNING_LIMITS",
    "SPAWN_TEST",
    "SPAWN_TRAIN",
    "TABLE_BODY",
    "TABLE_CENTER_XY",
    "TABLE_GEOM",
    "TABLE_SIZE",
    "TABLE_TOP_Z",
    "arm_joint_limits",
]

FINGERS: tuple[str, ...] = ("index", "middle", "ring", "thumb")

#: Name prefixes given when the robot MJCF files are attached into the scene (MjSpec.attach).
HAND_PREFIX = "hand/"
ARM_PREFIX = "lbr4/"

#: The 16 hand joints in Allegro order (index 0-3, middle 4-7, ring 8-11, thumb 12-15).
HAND_JOINTS: tuple[str, ...] = tuple(f"{HAND_PREFIX}{f}_j{k}" for f in FINGERS for k in range(4))
#: One position actuator per hand joint, same order and same names as the joints.
HAND_ACTUATORS: tuple[str, ...] = HAND_JOINTS
#: Hand link bodies, ``<finger>_link<k>`` with k = joint index within the finger.
HAND_BODIES: tuple[str, ...] = (
    f"{HAND_PREFIX}palm",
    *(f"{HAND_PREFIX}{f}_link{k}" for f in FINGERS for k in range(4)),
)
#: Distal links (the fingertip sphere belongs to them): contact here only = precision.
DISTAL_BODIES: tuple[str, ...] = tuple(f"{HAND_PREFIX}{f}_link3" for f in FINGERS)
FINGERTIP_GEOMS: tuple[str, ...] = tuple(f"{HAND_PREFIX}{f}_tip" for f in FINGERS)
FINGERTIP_SITES: tuple[str, ...] = FINGERTIP_GEOMS

PALM_BODY = f"{HAND_PREFIX}palm"
#: The grasp frame. Axes are the Allegro URDF palm_link axes: +x out of the palm's inner face
#: (the approach direction), +y toward the index finger and thumb, +z toward the fingertips.
#: Origin: the centre of the palm's inner face. Every palm pose in actions and plans is this site's.
PALM_SITE = f"{HAND_PREFIX}palm_grasp"
#: The body the hand hangs from: the arm's flange (arm variant) or the mocap body (floating).
HAND_ROOT_BODY = "hand_mount"
MOCAP_BODY = "hand_mocap"

#: The 7 LBR4 joints, base to flange (KUKA A1, A2, E1, A3, A4, A5, A6).
ARM_JOINTS: tuple[str, ...] = tuple(f"{ARM_PREFIX}j{k}" for k in range(7))
ARM_ACTUATORS: tuple[str, ...] = ARM_JOINTS
ARM_BODIES: tuple[str, ...] = tuple(f"{ARM_PREFIX}link{k}" for k in range(8))
FLANGE_SITE = f"{ARM_PREFIX}flange"

TABLE_BODY = "table"
TABLE_GEOM = "table_top"
OBJECT_BODY = "object"
OBJECT_JOINT = "object_free"
CAMERA = "depth_camera"

#: Preshape action order: joints 0 and 1 of index, middle, ring and thumb (paper Sec. IV-A).
PRESHAPE_INDICES: tuple[int, ...] = (0, 1, 4, 5, 8, 9, 12, 13)

_FACTS = Path(__file__).resolve().parent.parent / "assets" / "robots" / "allegro_limits.json"


@cache
def _hand_limits() -> np.ndarray:
    data = json.loads(_FACTS.read_text())["urdf_limits"]
    names = [f"{f}_j{k}" for f in FINGERS for k in range(4)]
    return np.array([data[j] for j in names], dtype=np.float64)


#: (16, 2) URDF joint limits [rad], Allegro order.
HAND_JOINT_LIMITS: np.ndarray = _hand_limits()
#: (8, 2) limits of the preshape action [rad]: the URDF limits of the preshape joints.
PRESHAPE_LIMITS: np.ndarray = HAND_JOINT_LIMITS[list(PRESHAPE_INDICES)]


@cache
def _planning_limits() -> np.ndarray:
    data = json.loads(_FACTS.read_text())["paper_code_limits"]
    lim = np.array([data[f"{f}_j{k}"] for f in FINGERS for k in (0, 1)], dtype=np.float64)
    # The paper's code bounds are looser than the URDF for some joints: intersect.
    lo = np.maximum(lim[:, 0], PRESHAPE_LIMITS[:, 0])
    hi = np.minimum(lim[:, 1], PRESHAPE_LIMITS[:, 1])
    return np.stack([lo, hi], axis=1)


#: (8, 2) preshape bounds used by the planners: the paper code's bounds (docs/method.md §3)
#: intersected with the URDF limits.
PRESHAPE_PLANNING_LIMITS: np.ndarray = _planning_limits()

#: Table (paper scene, docs/method.md §3): top 0.59 m above the floor, 0.61 m deep (along world x,
#: away from the robot) and 0.9125 m wide (along world y).
TABLE_TOP_Z = 0.59
#: Simulated time a placed object is left to settle on the table (env reset, scripted scenes) [s].
SETTLE_TIME = 0.4
TABLE_SIZE = (0.61, 0.9125)
TABLE_CENTER_XY = (0.65, 0.0)

#: Object spawn regions [[x_min, x_max], [y_min, y_max]] [m]. Test: the paper's 0.4 x 0.4 m region,
#: centred on the table. Train: the paper's larger region (0.9 x 0.6 m in the authors' frame), cut
#: to the table top less a 5 cm margin.
SPAWN_TEST: tuple[tuple[float, float], tuple[float, float]] = ((0.45, 0.85), (-0.2, 0.2))
SPAWN_TRAIN: tuple[tuple[float, float], tuple[float, float]] = ((0.40, 0.90), (-0.40, 0.40))

#: Arm configuration the paper's code starts from (lbr4_facts.json), [rad].
ARM_HOME_QPOS: tuple[float, ...] = (
    0.000109,
    -0.173989,
    0.000157,
    1.046714,
    0.000605,
    -0.000307,
    0.0000034,
)
#: Arm parked while the depth image is taken: straight up, behind the table (x = 0) and above the
#: camera's view (it cannot occlude the table or enter the segmentation box), [rad].
ARM_PARK_QPOS: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def arm_joint_limits() -> np.ndarray:
    """(7, 2) LBR4 joint limits [rad]: ±170° odd joints, ±120° even joints (lbr4_facts.json)."""
    deg = np.array([170, 120, 170, 120, 170, 120, 170], dtype=np.float64)
    return np.deg2rad(np.stack([-deg, deg], axis=1))
