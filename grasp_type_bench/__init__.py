"""grasp-type-bench: a MuJoCo benchmark for multi-fingered grasp planning with grasp types.

Reproduces Lu & Hermans, "Modeling Grasp Type Improves Learning-Based Grasp Planning"
(RA-L 2019) in simulation: an Allegro hand on a KUKA LBR4 arm, YCB objects, a Kinect-v2-like
depth camera, Gymnasium environments, the paper's planners and a benchmark runner.
"""

from __future__ import annotations

import os as _os
import sys as _sys

# Headless by default: on Linux without a display, render through EGL (Mesa or NVIDIA). Must be
# set before mujoco/dm_control pick a GL backend; an explicit MUJOCO_GL always wins.
if _sys.platform.startswith("linux") and not _os.environ.get("DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")
    _os.environ.setdefault("PYOPENGL_PLATFORM", _os.environ["MUJOCO_GL"])

from grasp_type_bench.envs import ENV_IDS, register_envs
from grasp_type_bench.errors import (
    AssetNotFoundError,
    ConfigError,
    GraspTypeBenchError,
    InvalidActionError,
    ModelCompileError,
    ObjectSettleError,
    ProtocolMismatchError,
    SegmentationError,
)
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type

register_envs()

__version__ = "0.1.0"

__all__ = [
    "ENV_IDS",
    "AssetNotFoundError",
    "ConfigError",
    "GraspType",
    "GraspTypeBenchError",
    "InvalidActionError",
    "ModelCompileError",
    "ObjectSettleError",
    "ProtocolMismatchError",
    "SegmentationError",
    "__version__",
    "parse_grasp_type",
]
