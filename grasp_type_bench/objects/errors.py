"""Errors of the objects stage (catalog, data roots, meshes, cache, downloads)."""

from __future__ import annotations

from grasp_type_bench.errors import AssetNotFoundError, ConfigError, GraspTypeBenchError

__all__ = [
    "DownloadError",
    "MeshError",
    "ObjectNotFoundError",
    "UnknownObjectError",
]


class UnknownObjectError(ConfigError, KeyError):
    """An object id or object-set name is not in the catalog."""

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0]) if self.args else ""


class ObjectNotFoundError(AssetNotFoundError):
    """A dataset root, or an object's mesh inside it, does not exist on this machine."""


class MeshError(GraspTypeBenchError, ValueError):
    """A mesh is unusable: empty, non-finite, zero volume or in the wrong units."""


class DownloadError(GraspTypeBenchError, RuntimeError):
    """A dataset download failed: HTTP error, checksum mismatch or a malformed archive."""
