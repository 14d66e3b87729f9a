"""The run's prepare phase: load every dataset object once, before any trial starts.

Loading a YCB or BigBird object decomposes its mesh with CoACD on first use (~20 s per object,
then cached; ``grasp_type_bench.objects``). Done inside the first trials, that time stalls the
workers without a word and poisons the ETA; done here, it runs one object per worker in parallel
under its own progress bar ("preparing N meshes"), and the trials then read the cache.
Built-in objects need no preparation.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["PREPARE_FN", "mesh_objects", "prepare_object", "prepare_tasks"]

#: The prepare function as the backends import it.
PREPARE_FN = "grasp_type_bench.bench.prepare:prepare_object"
_MESH_SOURCES = ("ycb", "bigbird")


def mesh_objects(object_ids: Sequence[str]) -> list[str]:
    """The ids among ``object_ids`` whose asset is a dataset mesh (unknown ids are skipped)."""
    from grasp_type_bench.objects import get_entry
    from grasp_type_bench.objects.errors import UnknownObjectError

    out = []
    for object_id in object_ids:
        try:
            source = get_entry(object_id).source
        except UnknownObjectError:
            continue
        if source in _MESH_SOURCES:
            out.append(object_id)
    return out


def prepare_tasks(object_ids: Sequence[str]) -> list[dict[str, Any]]:
    """One prepare task per dataset-mesh object."""
    return [{"object_id": object_id} for object_id in mesh_objects(object_ids)]


def prepare_object(task: Mapping[str, Any]) -> dict[str, Any]:
    """Load (decomposing on a cache miss) one object with the env's default decomposition.

    Returns:
        ``{"object_id", "cache": "hit" | "miss", "seconds"}``.
    """
    from grasp_type_bench.objects import load_object

    start = time.perf_counter()
    asset = load_object(str(task["object_id"]))
    return {
        "object_id": str(task["object_id"]),
        "cache": str((asset.provenance or {}).get("cache", "")),
        "seconds": time.perf_counter() - start,
    }
