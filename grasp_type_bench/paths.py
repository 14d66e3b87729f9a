"""Where shipped assets, user data roots and the cache live.

Shipped assets are found relative to the installed package, never the working directory.
External datasets come from an argument or an environment variable; nothing here downloads.
"""

from __future__ import annotations

import os
from pathlib import Path

import platformdirs

from grasp_type_bench.errors import AssetNotFoundError

__all__ = [
    "ENV_BIGBIRD",
    "ENV_CACHE",
    "ENV_YCB",
    "asset_path",
    "assets_dir",
    "cache_dir",
]

#: Environment variable naming the YCB data root (official layout ``<id>_<name>/google_16k/``).
ENV_YCB = "GRASP_TYPE_BENCH_YCB"
#: Environment variable naming the BigBird data root (``<name>/meshes/poisson.ply``).
ENV_BIGBIRD = "GRASP_TYPE_BENCH_BIGBIRD"
#: Environment variable overriding the cache directory (decompositions, processed meshes).
ENV_CACHE = "GRASP_TYPE_BENCH_CACHE"


def assets_dir() -> Path:
    """The shipped ``assets/`` folder (MJCF, bundled models), located from this file."""
    path = Path(__file__).resolve().parent / "assets"
    if not path.is_dir():
        raise AssetNotFoundError(
            f"the package's assets folder is missing: looked in {path}. "
            "Reinstall grasp-type-bench (pip install --force-reinstall grasp-type-bench)."
        )
    return path


def asset_path(*parts: str) -> Path:
    """Path of one shipped asset, e.g. ``asset_path("robots", "allegro_right.xml")``."""
    path = assets_dir().joinpath(*parts)
    if not path.exists():
        raise AssetNotFoundError(
            f"shipped asset {'/'.join(parts)!r} not found: looked in {path}. "
            "Reinstall grasp-type-bench."
        )
    return path


def cache_dir(create: bool = True) -> Path:
    """The cache directory: ``$GRASP_TYPE_BENCH_CACHE`` or the platform's user cache dir."""
    override = os.environ.get(ENV_CACHE)
    path = (
        Path(override).expanduser()
        if override
        else Path(platformdirs.user_cache_dir("grasp-type-bench"))
    )
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path
