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

The quaternion need not be normalised (any non-zero finite quaternion is normalised, robustly:
components up to float64's maximum are fine); positions must lie in the workspace box
``PALM_POSITION_BOUNDS``. ``grasp_type`` follows the Discrete space's own rule (a Python int or a
0-d numpy integer; floats, strings and bytes are refused), so :func:`parse_action` and
``action_space().contains`` agree on it. Arrays must hold real numbers (integer or floating
dtype: bool, complex, object and masked arrays are refused); unknown keys are refused. The
caller's arrays are never modified.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from grasp_type_bench.errors import InvalidActionError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.objects.catalog import suggest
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


#: The action's keys, in the space's order.
_KEYS = ("grasp_type", "palm_pose", "preshape")

#: Quaternions shorter than this are refused as zero (kept from the first version's check).
_MIN_QUATERNION_NORM = 1e-6

_GRASP_TYPE_SPACE = spaces.Discrete(len(GraspType))

_KIND_NAMES = {"b": "bool", "c": "complex", "O": "object", "U": "string", "S": "bytes"}


def action_space() -> spaces.Dict:
    """The env's action space (see module docstring)."""
    pose_low = np.concatenate([PALM_POSITION_BOUNDS[0], -np.ones(4)])
    pose_high = np.concatenate([PALM_POSITION_BOUNDS[1], np.ones(4)])
    return spaces.Dict(
        {
            "grasp_type": spaces.Discrete(len(GraspType)),  # same rule as _GRASP_TYPE_SPACE
            "palm_pose": spaces.Box(pose_low, pose_high, dtype=np.float64),
            "preshape": spaces.Box(
                C.PRESHAPE_LIMITS[:, 0].copy(), C.PRESHAPE_LIMITS[:, 1].copy(), dtype=np.float64
            ),
        }
    )


def _check_keys(action: Mapping[str, Any]) -> None:
    unknown = [k for k in action if k not in _KEYS]
    if unknown:
        key = unknown[0]
        hint = suggest(key, _KEYS) if isinstance(key, str) else ""
        raise InvalidActionError(
            f"action has unknown key {key!r}; valid keys: {', '.join(_KEYS)}.{hint}"
        )
    missing = [k for k in _KEYS if k not in action]
    if missing:
        raise InvalidActionError(
            f"action is missing {missing[0]!r}; expected keys {', '.join(_KEYS)}"
        )


def _grasp_type(raw: Any) -> GraspType:
    # Exactly the Discrete space's own rule (Python ints incl. bool and GraspType, and 0-d numpy
    # integer values castable to int64), so ``parse_action`` and ``action_space().contains``
    # never disagree on this field; floats (0.7, 1.0), strings and bytes are refused.
    if _GRASP_TYPE_SPACE.contains(raw):
        return GraspType(int(raw))
    valid = ", ".join(f"{t.value} ({t.label})" for t in GraspType)
    kind = type(raw).__name__
    if isinstance(raw, np.ndarray):
        kind = f"{raw.dtype} array of shape {raw.shape}"
    elif isinstance(raw, np.generic):
        kind = str(raw.dtype)
    raise InvalidActionError(
        f"action['grasp_type'] = {raw!r} ({kind}) is invalid; valid: {valid} "
        "(an int or a 0-d numpy integer)"
    )


def _array(action: Mapping[str, Any], key: str, size: int) -> np.ndarray:
    """A fresh float64 copy of ``action[key]`` (the caller's array is never written)."""
    raw = action[key]
    if isinstance(raw, np.ma.MaskedArray):
        raise InvalidActionError(
            f"action[{key!r}] is a masked array; pass a plain array of {size} real numbers"
        )
    try:
        arr = np.asarray(raw)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidActionError(f"action[{key!r}] is not numeric: {raw!r}") from exc
    # Only real numbers: bool, complex (its imaginary part would be dropped), object and string
    # arrays are refused rather than silently converted.
    if arr.dtype.kind not in "iuf":
        raise InvalidActionError(
            f"action[{key!r}] has dtype {arr.dtype} ({_KIND_NAMES.get(arr.dtype.kind, 'other')}); "
            f"valid: {size} real numbers (integer or floating dtype)"
        )
    arr = np.array(arr, dtype=np.float64).reshape(-1)  # always a copy
    if arr.shape != (size,):
        raise InvalidActionError(f"action[{key!r}] must have {size} values, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidActionError(f"action[{key!r}] has non-finite values: {arr.tolist()}")
    return arr


def _unit_quaternion(quat: np.ndarray) -> np.ndarray:
    """``quat`` / |quat|, computed without overflow or underflow (finite input)."""
    scale = float(np.max(np.abs(quat)))
    if scale == 0.0:
        raise InvalidActionError(f"action['palm_pose'] quaternion {quat.tolist()} has zero norm")
    # Dividing by the largest magnitude first keeps every square in [0, 1], so components up to
    # float64's maximum (and down to its smallest subnormal) normalise exactly.
    scaled = quat / scale
    # an exactly rounded sum (math.fsum), not numpy's BLAS norm: the same on every CPU
    norm = math.sqrt(math.fsum(float(v) * float(v) for v in scaled))
    if scale * norm < _MIN_QUATERNION_NORM:
        raise InvalidActionError(
            f"action['palm_pose'] quaternion {quat.tolist()} has zero norm "
            f"(below {_MIN_QUATERNION_NORM})"
        )
    unit: np.ndarray = scaled / norm
    return unit


def parse_action(action: Mapping[str, Any]) -> ParsedAction:
    """Validate an action dict; raises :class:`InvalidActionError` naming the bad field.

    The input is never modified; the returned arrays are fresh read-only copies.
    """
    if not isinstance(action, Mapping):
        raise InvalidActionError(f"action must be a dict, got {type(action).__name__}")
    _check_keys(action)
    grasp_type = _grasp_type(action["grasp_type"])
    pose = _array(action, "palm_pose", 7)
    lo, hi = PALM_POSITION_BOUNDS
    if np.any(pose[:3] < lo) or np.any(pose[:3] > hi):
        raise InvalidActionError(
            f"action['palm_pose'] position {pose[:3].tolist()} is outside the workspace "
            f"[{lo.tolist()}, {hi.tolist()}] m"
        )
    pose[3:] = _unit_quaternion(pose[3:])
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
    preshape = np.clip(preshape, low, high)
    pose.setflags(write=False)
    preshape.setflags(write=False)
    return ParsedAction(grasp_type=grasp_type, palm_pose=pose, preshape=preshape)
