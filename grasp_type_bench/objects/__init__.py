"""Objects: the catalog and named sets, dataset readers, the cached mesh pipeline, built-ins.

>>> from grasp_type_bench.objects import load_object, object_set
>>> asset = load_object("builtin/mug")          # no dataset needed
>>> object_set("paper")[:2]
('073-a_lego_duplo', '006_mustard_bottle')

Names are re-exported lazily, so ``import grasp_type_bench.objects`` (the CLI) does not load
trimesh, mujoco and CoACD until an object is needed.
"""

from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING, Any

from grasp_type_bench._lazy import lazy_exports

if TYPE_CHECKING:
    from grasp_type_bench.objects.asset import COLLISION_GROUP, VISUAL_GROUP, ObjectAsset
    from grasp_type_bench.objects.catalog import (
        DEFAULT_DENSITY,
        OBJECT_SETS,
        CatalogEntry,
        catalog,
        get_entry,
        object_set,
    )
    from grasp_type_bench.objects.datasets import find_bigbird_mesh, find_ycb_mesh, ycb_available
    from grasp_type_bench.objects.decomposition import CoacdParams
    from grasp_type_bench.objects.errors import (
        DownloadError,
        MeshError,
        ObjectNotFoundError,
        UnknownObjectError,
    )
    from grasp_type_bench.objects.loader import load_object
    from grasp_type_bench.objects.mesh import load_mesh
    from grasp_type_bench.objects.poses import sample_object_pose

_EXPORTS: dict[str, str] = {
    "COLLISION_GROUP": "asset",
    "VISUAL_GROUP": "asset",
    "ObjectAsset": "asset",
    "DEFAULT_DENSITY": "catalog",
    "OBJECT_SETS": "catalog",
    "CatalogEntry": "catalog",
    "catalog": "catalog",
    "get_entry": "catalog",
    "object_set": "catalog",
    "find_bigbird_mesh": "datasets",
    "find_ycb_mesh": "datasets",
    "ycb_available": "datasets",
    "CoacdParams": "decomposition",
    "DownloadError": "errors",
    "MeshError": "errors",
    "ObjectNotFoundError": "errors",
    "UnknownObjectError": "errors",
    "load_object": "loader",
    "load_mesh": "mesh",
    "sample_object_pose": "poses",
}

__all__ = [
    "COLLISION_GROUP",
    "DEFAULT_DENSITY",
    "OBJECT_SETS",
    "VISUAL_GROUP",
    "CatalogEntry",
    "CoacdParams",
    "DownloadError",
    "MeshError",
    "ObjectAsset",
    "ObjectNotFoundError",
    "UnknownObjectError",
    "catalog",
    "find_bigbird_mesh",
    "find_ycb_mesh",
    "get_entry",
    "load_mesh",
    "load_object",
    "object_set",
    "sample_object_pose",
    "ycb_available",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())


class _ObjectsPackage(types.ModuleType):
    """Keeps a re-exported name that is also a submodule's name (``catalog``) the re-export.

    Importing a submodule binds it as an attribute of its package, which would shadow the lazy
    ``catalog`` function with the ``catalog`` module; bind the function instead, as the eager
    ``from .catalog import catalog`` used to.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if (
            isinstance(value, types.ModuleType)
            and _EXPORTS.get(name) == name
            and value.__name__ == f"{self.__name__}.{name}"
        ):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _ObjectsPackage
