"""Objects: the catalog and named sets, dataset readers, the cached mesh pipeline, built-ins.

>>> from grasp_type_bench.objects import load_object, object_set
>>> asset = load_object("builtin/mug")          # no dataset needed
>>> object_set("paper")[:2]
('073-a_lego_duplo', '006_mustard_bottle')
"""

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
