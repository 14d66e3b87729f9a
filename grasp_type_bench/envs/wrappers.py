"""RL-ready action space: a flat, normalised ``Box`` in place of the env's ``Dict`` action.

Learners such as Stable-Baselines3's PPO accept ``Box`` (and ``Discrete``) actions but not a
``Dict``, and Gymnasium has no standard wrapper that flattens a ``Dict`` action into a
continuous box. :class:`FlatGraspAction` does that, with every entry in [-1, 1]:

===== ================ =========================================================================
index meaning          mapping to the env's action
===== ================ =========================================================================
0     grasp type       [-1, 1] cut into M equal bins, bin k = :class:`GraspType` k (M = 2:
                       below 0 precision, 0 and above power); the inverse gives the bin centre
1-3   palm x, y, z     linear onto ``position_bounds`` [m] (default: over the table top, from
                       the table up 0.4 m)
4-7   palm qw, qx,     normalised (a quaternion of norm below 1e-6 becomes the identity); the
      qy, qz           inverse gives the unit quaternion with qw >= 0
8-15  preshape         linear onto the joint limits ``PRESHAPE_LIMITS`` [rad] (joints 0, 1 of
                       index, middle, ring, thumb)
===== ================ =========================================================================

:meth:`FlatGraspAction.action` maps flat to dict (values outside [-1, 1] are clipped) and
:meth:`FlatGraspAction.reverse_action` dict to flat; ``reverse_action(action(a))`` gives back
``a`` up to the type's bin and the quaternion's sign and scale.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from grasp_type_bench._linalg import norm
from grasp_type_bench.envs.actions import PALM_POSITION_BOUNDS
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C

__all__ = ["DEFAULT_POSITION_BOUNDS", "FLAT_ACTION_SIZE", "FlatGraspAction"]

#: Length of the flat action.
FLAT_ACTION_SIZE = 16
_HX, _HY = C.TABLE_SIZE[0] / 2.0, C.TABLE_SIZE[1] / 2.0
#: Palm positions the flat action spans by default [[x0, y0, z0], [x1, y1, z1]] [m]: the table
#: top's footprint, from the table's surface up 0.4 m.
DEFAULT_POSITION_BOUNDS: tuple[tuple[float, float, float], tuple[float, float, float]] = (
    (C.TABLE_CENTER_XY[0] - _HX, C.TABLE_CENTER_XY[1] - _HY, C.TABLE_TOP_Z),
    (C.TABLE_CENTER_XY[0] + _HX, C.TABLE_CENTER_XY[1] + _HY, C.TABLE_TOP_Z + 0.4),
)


class FlatGraspAction(gym.ActionWrapper):
    """Expose a ``GraspType-v0`` env with a flat ``Box(16,)`` action in [-1, 1] (module
    docstring: the layout).

    Args:
        env: A ``GraspType-v0`` or ``GraspTypeFloating-v0`` env (or a wrapper of one).
        position_bounds: ``[[x0, y0, z0], [x1, y1, z1]]`` [m] that entries 1-3 span; inside
            the env's workspace ``PALM_POSITION_BOUNDS``.

    Raises:
        ConfigError: Bounds that are not ordered or leave the env's workspace.
    """

    def __init__(
        self,
        env: gym.Env,
        position_bounds: Sequence[Sequence[float]] = DEFAULT_POSITION_BOUNDS,
    ) -> None:
        super().__init__(env)
        bounds = np.asarray(position_bounds, dtype=np.float64)
        ws_lo, ws_hi = PALM_POSITION_BOUNDS
        if (
            bounds.shape != (2, 3)
            or not np.isfinite(bounds).all()
            or np.any(bounds[0] >= bounds[1])
            or np.any(bounds[0] < ws_lo)
            or np.any(bounds[1] > ws_hi)
        ):
            raise ConfigError(
                f"position_bounds must be [[x0, y0, z0], [x1, y1, z1]] with x0 < x1 (...) inside "
                f"the workspace [{ws_lo.tolist()}, {ws_hi.tolist()}] m, got {bounds.tolist()}"
            )
        self.position_bounds = bounds
        self.n_types = len(GraspType)
        self.action_space = spaces.Box(-1.0, 1.0, (FLAT_ACTION_SIZE,), dtype=np.float32)

    def action(self, action: Any) -> dict[str, Any]:
        """Flat (16,) in [-1, 1] -> the env's dict action."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        if a.shape != (FLAT_ACTION_SIZE,) or not np.isfinite(a).all():
            raise ConfigError(
                f"flat action must be {FLAT_ACTION_SIZE} finite numbers, got shape {a.shape}"
            )
        k = min(self.n_types - 1, int((a[0] + 1.0) / 2.0 * self.n_types))
        lo, hi = self.position_bounds
        position = lo + (a[1:4] + 1.0) / 2.0 * (hi - lo)
        quat = a[4:8]
        length = norm(quat)
        quat = quat / length if length >= 1e-6 else np.array([1.0, 0.0, 0.0, 0.0])
        low, high = C.PRESHAPE_LIMITS[:, 0], C.PRESHAPE_LIMITS[:, 1]
        preshape = low + (a[8:16] + 1.0) / 2.0 * (high - low)
        return {
            "grasp_type": int(GraspType(k)),
            "palm_pose": np.concatenate([position, quat]),
            "preshape": np.clip(preshape, low, high),
        }

    def reverse_action(self, action: Mapping[str, Any]) -> np.ndarray:
        """The env's dict action -> flat (16,) float32 in [-1, 1] (positions outside
        ``position_bounds`` are clipped to them)."""
        k = int(GraspType(int(np.asarray(action["grasp_type"]).reshape(()))))
        pose = np.asarray(action["palm_pose"], dtype=np.float64).reshape(7)
        preshape = np.asarray(action["preshape"], dtype=np.float64).reshape(8)
        lo, hi = self.position_bounds
        quat = pose[3:] / norm(pose[3:])
        quat = quat if quat[0] >= 0 else -quat
        low, high = C.PRESHAPE_LIMITS[:, 0], C.PRESHAPE_LIMITS[:, 1]
        flat = np.concatenate(
            [
                [-1.0 + (2 * k + 1) / self.n_types],
                2.0 * (pose[:3] - lo) / (hi - lo) - 1.0,
                quat,
                2.0 * (preshape - low) / (high - low) - 1.0,
            ]
        )
        return np.clip(flat, -1.0, 1.0).astype(np.float32)
