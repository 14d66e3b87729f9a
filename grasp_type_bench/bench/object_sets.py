"""Object sets of the benchmark protocols, including sets resolved at run time from a data root.

The objects stage names fixed sets (``paper``, ``ycb-train``, ``builtin-paper``, ...;
:func:`grasp_type_bench.objects.object_set`). The benchmark adds sets whose members depend on
what the data root holds, resolved when a run starts:

* ``ycb-all``: every YCB object of the catalog whose mesh is in the YCB data root
  (``$GRASP_TYPE_BENCH_YCB``) in one of the official layouts (the Google 16k scan, else the
  Berkeley TSDF/Poisson meshes; :data:`~grasp_type_bench.objects.datasets.YCB_MESH_CANDIDATES`),
  in catalog order. Objects the catalog models as built-in shapes (``001_chips_can`` has no scan)
  are not YCB meshes and are left out. The meshes are validated and decomposed in the run's
  prepare phase; a mesh that fails there stops the run naming the object.

The resolved ids are written into the results directory's header, so a directory is never
extended with another root's object list (the store refuses it, naming both lists).
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["RUNTIME_SETS", "resolve_object_set", "ycb_all"]


def ycb_all() -> tuple[str, ...]:
    """The catalog's YCB objects whose mesh the YCB data root holds (see the module docstring).

    Raises:
        ObjectNotFoundError: The data root is not set or not a directory (with the fix).
    """
    from grasp_type_bench.objects import catalog, ycb_available
    from grasp_type_bench.objects.datasets import resolve_root

    resolve_root("ycb", None, "ycb-all")  # a missing root is an error, not an empty set
    return tuple(
        object_id
        for object_id, entry in catalog().items()
        if entry.source == "ycb" and ycb_available(object_id)
    )


#: Sets resolved at run time, by name.
RUNTIME_SETS: dict[str, Callable[[], tuple[str, ...]]] = {"ycb-all": ycb_all}


def resolve_object_set(name: str) -> tuple[str, ...]:
    """The ids of object set ``name``: a run-time set (:data:`RUNTIME_SETS`) or the objects stage's.

    Raises:
        UnknownObjectError: No such set (the message lists the sets).
        ObjectNotFoundError: A run-time set's data root is missing.
    """
    if name in RUNTIME_SETS:
        return RUNTIME_SETS[name]()
    from grasp_type_bench.objects import object_set
    from grasp_type_bench.objects.errors import UnknownObjectError

    try:
        return tuple(object_set(name))
    except UnknownObjectError as exc:
        raise UnknownObjectError(
            f"{exc} Run-time sets of the benchmark: {', '.join(RUNTIME_SETS)}."
        ) from None
