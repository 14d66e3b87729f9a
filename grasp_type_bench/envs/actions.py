"""The env's action space and its validation.

An action is a dict:

=========== =================== ======================================== =====================
key         space               meaning                                  unit / range
=========== =================== ======================================== =====================
grasp_type  Discrete(M)         0 precision, 1 power (:class:`GraspType`)  -
palm_pose   Box(7,) float64     palm site [x, y, z, qw, qx, qy, qz]      m (world), unit quat
preshape    Box(8,) float64     joints 0, 1 of index, middle, ring,      rad, URDF limits
                                thumb (Allegro 0, 1, 4, 5, 8, 9, 12, 13)
=========== =================== ======================================== =====================

The quaternion need not be normalised (any non-zero finite quaternion is normalised); positions
must lie in the workspace box ``PALM_POSITION_BOUNDS``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from grasp_type_bench.errors import InvalidActionError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C

__all__ = ["PALM_POSITION_BOUNDS", "ParsedAction", "action_space", "parse_action"]

#: Palm positions the env accepts [[x_min, y_min, z_min], [x_max, y_max, z_max]] [m].
PALM_POSITION_BOUNDS = np.array([[-1.5, -1.5, 0.0], [1.5, 1.5, 2.0]])


@dataclass(frozen=True)
class ParsedAction:
    """A validated action."""

    grasp_type: GraspType
    palm_pose: np.ndarray
    preshape: np.ndarray


def action_space() -> spaces.Dict:
    """The env's action space (see module docstring)."""
    pose_low = np.concatenate([PALM_POSITION_BOUNDS[0], -np.ones(4)])
    pose_high = np.concatenate([PALM_POSITION_BOUNDS[1], np.ones(4)])
    return spaces.Dict(
        {
            "grasp_type": spaces.Discrete(len(GraspType)),
            "palm_pose": spaces.Box(pose_low, pose_high, dtype=np.float64),
            "preshape": spaces.Box(
                C.PRESHAPE_LIMITS[:, 0].copy(), C.PRESHAPE_LIMITS[:, 1].copy(), dtype=np.float64
            ),
        }
    )


def _array(action: Mapping[str, Any], key: str, size: int) -> np.ndarray:
    if key not in action:
        raise InvalidActionError(
            f"action is missing {key!r}; expected keys grasp_type, palm_pose, preshape"
        )
    try:
        arr = np.asarray(action[key], dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidActionError(f"action[{key!r}] is not numeric: {action[key]!r}") from exc
    if arr.shape != (size,):
        raise InvalidActionError(f"action[{key!r}] must have {size} values, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidActionError(f"action[{key!r}] has non-finite values: {arr.tolist()}")
    return arr


def parse_action(action: Mapping[str, Any]) -> ParsedAction:
    """Validate an action dict; raises :class:`InvalidActionError` naming the bad field."""
    if not isinstance(action, Mapping):
        raise InvalidActionError(f"action must be a dict, got {type(action).__name__}")
    raw_type = action.get("grasp_type")
    try:
        grasp_type = GraspType(int(np.asarray(raw_type).reshape(())))
    except (TypeError, ValueError) as exc:
        valid = ", ".join(f"{t.value} ({t.label})" for t in GraspType)
        raise InvalidActionError(
            f"action['grasp_type'] = {raw_type!r} is invalid; valid: {valid}"
        ) from exc
    pose = _array(action, "palm_pose", 7)
    lo, hi = PALM_POSITION_BOUNDS
    if np.any(pose[:3] < lo) or np.any(pose[:3] > hi):
        raise InvalidActionError(
            f"action['palm_pose'] position {pose[:3].tolist()} is outside the workspace "
            f"[{lo.tolist()}, {hi.tolist()}] m"
        )
    norm = float(np.linalg.norm(pose[3:]))
    if norm < 1e-6:
        raise InvalidActionError(
            f"action['palm_pose'] quaternion {pose[3:].tolist()} has zero norm"
        )
    pose[3:] /= norm
    preshape = _array(action, "preshape", 8)
    low, high = C.PRESHAPE_LIMITS[:, 0], C.PRESHAPE_LIMITS[:, 1]
    bad = np.flatnonzero((preshape < low - 1e-9) | (preshape > high + 1e-9))
    if bad.size:
        i = int(bad[0])
        joint = C.HAND_JOINTS[C.PRESHAPE_INDICES[i]]
        raise InvalidActionError(
            f"action['preshape'][{i}] ({joint}) = {float(preshape[i])!r} rad is outside its limits "
            f"[{low[i]}, {high[i]}]"
        )
    return ParsedAction(
        grasp_type=grasp_type, palm_pose=pose, preshape=np.clip(preshape, low, high)
    )
