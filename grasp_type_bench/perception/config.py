"""Settings of the perception pipeline, as one frozen, validated dataclass."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.sim.constants import TABLE_CENTER_XY, TABLE_SIZE, TABLE_TOP_Z

__all__ = ["RANSAC_BACKENDS", "PerceptionConfig", "default_workspace"]

#: Table-plane RANSAC implementations (docs/perception.md has the timing behind the default).
RANSAC_BACKENDS: tuple[str, ...] = ("numpy", "sklearn")

#: Margin [m] the default workspace keeps inside the table's edges, so the table's sides and
#: anything beyond the table (floor, robot base at x = 0) never enter the cloud.
_XY_MARGIN = 0.02
#: How far below the table top the workspace starts [m]: the table itself must be in the crop,
#: because RANSAC fits the plane to it and the voxel grid keeps it (paper Sec. III-B).
_BELOW_TABLE = 0.02
#: Height of the workspace above the table top [m]: taller than every object in the paper's sets.
_ABOVE_TABLE = 0.5


def default_workspace() -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Default workspace: the table extent shrunk by 2 cm, from 2 cm below to 0.5 m above the top.

    Returns:
        ``(low, high)`` world-frame corners [m] of the axis-aligned workspace box.
    """
    cx, cy = TABLE_CENTER_XY
    hx, hy = TABLE_SIZE[0] / 2 - _XY_MARGIN, TABLE_SIZE[1] / 2 - _XY_MARGIN
    low = (cx - hx, cy - hy, TABLE_TOP_Z - _BELOW_TABLE)
    high = (cx + hx, cy + hy, TABLE_TOP_Z + _ABOVE_TABLE)
    return low, high


_WS_LOW, _WS_HIGH = default_workspace()


@dataclass(frozen=True)
class PerceptionConfig:
    """Settings of :func:`~grasp_type_bench.perception.extract_features`.

    Attributes:
        workspace_low: World-frame lower corner of the axis-aligned crop box [m]. Points outside
            the box are dropped before anything else; the default box (table extent shrunk by
            2 cm, from 2 cm below the table top to 0.5 m above it) also keeps robot points out.
        workspace_high: World-frame upper corner of the crop box [m].
        min_height: Points more than this above the table plane are the object [m] (1 cm).
        min_object_points: Fewer segmented points than this raise ``EmptySegmentationError``.
        ransac_backend: ``"numpy"`` (vectorised, default) or ``"sklearn"`` (RANSACRegressor).
        ransac_sample_size: RANSAC runs on a random subsample of this many workspace points.
        ransac_iterations: Number of plane hypotheses (numpy) or maximum trials (sklearn).
        ransac_threshold: Inlier distance to the plane [m].
        ransac_seed: Seed of the subsample and of the hypotheses: same input, same plane.
        max_table_tilt_deg: The table normal must lie within this angle of world +z [deg].
        min_table_inliers: A plane with fewer inliers in the subsample is not a table.
        grid_dim: Voxels per side of the occupancy grid (paper: 20).
        voxel_size: Voxel side length [m] (paper: 0.01).
    """

    workspace_low: tuple[float, float, float] = _WS_LOW
    workspace_high: tuple[float, float, float] = _WS_HIGH
    min_height: float = 0.01
    min_object_points: int = 50
    ransac_backend: Literal["numpy", "sklearn"] = "numpy"
    ransac_sample_size: int = 5000
    ransac_iterations: int = 100
    ransac_threshold: float = 0.005
    ransac_seed: int = 0
    max_table_tilt_deg: float = 20.0
    min_table_inliers: int = 200
    grid_dim: int = 20
    voxel_size: float = 0.01

    def __post_init__(self) -> None:
        low = _triple("workspace_low", self.workspace_low)
        high = _triple("workspace_high", self.workspace_high)
        object.__setattr__(self, "workspace_low", low)
        object.__setattr__(self, "workspace_high", high)
        if not all(lo < hi for lo, hi in zip(low, high, strict=True)):
            raise ConfigError(
                f"PerceptionConfig.workspace_low must be below workspace_high on every axis, "
                f"got low={low}, high={high}"
            )
        _number("min_height", self.min_height, low=0.0)
        _number("ransac_threshold", self.ransac_threshold, low=0.0, strict=True)
        _number("voxel_size", self.voxel_size, low=0.0, strict=True)
        _number("max_table_tilt_deg", self.max_table_tilt_deg, low=0.0, strict=True)
        if self.max_table_tilt_deg >= 90.0:
            raise ConfigError(
                f"PerceptionConfig.max_table_tilt_deg must be below 90 [deg], "
                f"got {self.max_table_tilt_deg!r}"
            )
        _integer("min_object_points", self.min_object_points, low=1)
        _integer("ransac_sample_size", self.ransac_sample_size, low=3)
        _integer("ransac_iterations", self.ransac_iterations, low=1)
        _integer("ransac_seed", self.ransac_seed, low=0)
        _integer("min_table_inliers", self.min_table_inliers, low=3)
        _integer("grid_dim", self.grid_dim, low=1)
        if self.ransac_backend not in RANSAC_BACKENDS:
            raise ConfigError(
                f"PerceptionConfig.ransac_backend must be one of {list(RANSAC_BACKENDS)}, "
                f"got {self.ransac_backend!r}"
            )


def _triple(name: str, value: object) -> tuple[float, float, float]:
    try:
        items = tuple(float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        items = ()
    if len(items) != 3 or not all(math.isfinite(v) for v in items):
        raise ConfigError(
            f"PerceptionConfig.{name} must be three finite numbers [m], got {value!r}"
        )
    return (items[0], items[1], items[2])


def _number(name: str, value: object, *, low: float, strict: bool = False) -> None:
    bad = isinstance(value, bool) or not isinstance(value, (int, float))
    if not bad:
        v = float(value)  # type: ignore[arg-type]
        bad = not math.isfinite(v) or (v <= low if strict else v < low)
    if bad:
        rel = ">" if strict else ">="
        raise ConfigError(
            f"PerceptionConfig.{name} must be a finite number {rel} {low}, got {value!r}"
        )


def _integer(name: str, value: object, *, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"PerceptionConfig.{name} must be an integer >= {low}, got {value!r}")
