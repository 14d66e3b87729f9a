"""Typed, JSON-friendly configuration of the grasp envs (everything ``gym.make`` accepts)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from grasp_type_bench.configs import coerce_config
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.camera_config import CameraConfig
from grasp_type_bench.sim.executor import TrialConfig

__all__ = [
    "SPAWN_REGIONS",
    "camera_config",
    "decomposition_params",
    "spawn_region",
    "trial_config",
]

#: Named spawn regions (see :mod:`grasp_type_bench.sim.constants`).
SPAWN_REGIONS = {"test": C.SPAWN_TEST, "train": C.SPAWN_TRAIN}


@dataclass(frozen=True)
class SpawnRegion:
    """Rectangle on the table where object origins are placed [m]."""

    x: tuple[float, float]
    y: tuple[float, float]

    def to_list(self) -> list[list[float]]:
        """JSON form."""
        return [list(self.x), list(self.y)]


def spawn_region(value: str | Sequence[Sequence[float]] | None) -> SpawnRegion:
    """``"test"``, ``"train"`` or ``[[x_min, x_max], [y_min, y_max]]`` (on the table top)."""
    if value is None:
        value = "test"
    if isinstance(value, str):
        if value not in SPAWN_REGIONS:
            raise ConfigError(
                f"spawn_region {value!r} unknown; valid: {sorted(SPAWN_REGIONS)} "
                "or [[x0, x1], [y0, y1]]"
            )
        value = SPAWN_REGIONS[value]
    try:
        (x0, x1), (y0, y1) = ((float(a), float(b)) for a, b in value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(
            f"spawn_region must be [[x_min, x_max], [y_min, y_max]], got {value!r}"
        ) from exc
    cx, cy = C.TABLE_CENTER_XY
    hx, hy = C.TABLE_SIZE[0] / 2, C.TABLE_SIZE[1] / 2
    if not all(math.isfinite(v) for v in (x0, x1, y0, y1)) or x0 > x1 or y0 > y1:
        raise ConfigError(f"spawn_region bounds must be finite and ordered, got {value!r}")
    if x0 < cx - hx or x1 > cx + hx or y0 < cy - hy or y1 > cy + hy:
        raise ConfigError(
            f"spawn_region {value!r} leaves the table top x in [{cx - hx:.4f}, {cx + hx:.4f}], "
            f"y in [{cy - hy:.4f}, {cy + hy:.4f}] m"
        )
    return SpawnRegion((x0, x1), (y0, y1))


def camera_config(value: CameraConfig | dict[str, Any] | None) -> CameraConfig:
    """A :class:`CameraConfig` from None, itself or a dict of its fields."""
    return coerce_config(CameraConfig, value, "camera")


def trial_config(value: TrialConfig | dict[str, Any] | None) -> TrialConfig:
    """A :class:`TrialConfig` from None, itself or a dict of its fields (nested dicts allowed)."""
    return coerce_config(TrialConfig, value, "trial")


def decomposition_params(
    coacd: Any, per_object: Mapping[str, Any] | None, object_ids: Sequence[str]
) -> tuple[Any, dict[str, Any]]:
    """Convex-decomposition parameters: ``(common, {object_id: override})``. ``coacd`` (a
    ``CoacdParams`` or a dict of its fields; None: the defaults) holds for every object but those
    of ``per_object`` (the same forms; a dict's fields replace ``coacd``'s).

    Raises:
        ConfigError: an unknown field, a bad value, or an id that is not among ``object_ids``.
    """
    from grasp_type_bench.objects.decomposition import CoacdParams

    common = coerce_config(CoacdParams, coacd, "coacd")
    out: dict[str, Any] = {}
    for oid, value in (per_object or {}).items():
        if oid not in object_ids:
            raise ConfigError(
                f"coacd_per_object names {oid!r}, which is not one of the env's objects "
                f"{list(object_ids)}"
            )
        if isinstance(value, Mapping):
            value = {**common.to_dict(), **value}
        out[oid] = coerce_config(CoacdParams, value, f"coacd_per_object[{oid!r}]")
    return common, out
