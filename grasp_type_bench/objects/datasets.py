"""Readers for the YCB and BigBird data roots, in their official layouts.

YCB (ycb-benchmarks per-object archives): ``<root>/<id>_<name>/google_16k/textured.obj``; objects
without a Google scan have the Berkeley meshes ``tsdf/`` and ``poisson/`` instead.
BigBird (processed meshes): ``<root>/<name>/meshes/poisson.ply`` (``tsdf.ply``), or the textured
``<root>/<name>/textured_meshes/optimized_*_textured_mesh.ply``.
Nothing here downloads: a missing root or object raises :class:`ObjectNotFoundError` naming where
it looked, the ids it knows and the command that fixes it.
"""

from __future__ import annotations

import os
from pathlib import Path

from grasp_type_bench.objects.catalog import OBJECT_SETS, suggest
from grasp_type_bench.objects.errors import ObjectNotFoundError
from grasp_type_bench.paths import ENV_BIGBIRD, ENV_YCB

__all__ = [
    "BIGBIRD_MESH_CANDIDATES",
    "YCB_MESH_CANDIDATES",
    "find_bigbird_mesh",
    "find_ycb_mesh",
    "resolve_root",
    "ycb_available",
]

#: Mesh files tried inside ``<root>/<id>/``, best first: the Google 16k scan, then Berkeley's.
YCB_MESH_CANDIDATES: tuple[str, ...] = (
    "google_16k/textured.obj",
    "google_16k/nontextured.ply",
    "google_16k/nontextured.stl",
    "tsdf/textured.obj",
    "tsdf/nontextured.ply",
    "poisson/textured.obj",
    "poisson/nontextured.ply",
)

#: Mesh files tried inside ``<root>/<name>/``, best first.
BIGBIRD_MESH_CANDIDATES: tuple[str, ...] = (
    "meshes/poisson.ply",
    "textured_meshes/optimized_poisson_textured_mesh.ply",
    "meshes/tsdf.ply",
    "textured_meshes/optimized_tsdf_textured_mesh.ply",
)

_FIX = {
    "ycb": (
        "Fetch it with `grasp-type-bench download ycb --objects {ids} --dest DIR` and "
        f"`export {ENV_YCB}=DIR`, or pass ycb_root=DIR."
    ),
    "bigbird": (
        "Download the BigBird processed meshes (http://rll.berkeley.edu/bigbird/) into DIR/<name>/ "
        f"and `export {ENV_BIGBIRD}=DIR`, or pass bigbird_root=DIR."
    ),
}
_ENV = {"ycb": ENV_YCB, "bigbird": ENV_BIGBIRD}
_LABEL = {"ycb": "YCB", "bigbird": "BigBird"}


def resolve_root(dataset: str, root: str | os.PathLike[str] | None, object_id: str = "ID") -> Path:
    """The data root of ``dataset`` ("ycb" or "bigbird"): the argument, else the env variable.

    Raises:
        ObjectNotFoundError: no root is given, or it is not a directory.
    """
    env = _ENV[dataset]
    fix = _FIX[dataset].format(ids=object_id)
    if root is None:
        value = os.environ.get(env)
        if not value:
            raise ObjectNotFoundError(
                f"the {_LABEL[dataset]} data root is not set (needed for {object_id!r}): looked "
                f"for an argument and ${env}. {fix}"
            )
        origin, path = f"${env}", Path(value).expanduser()
    else:
        origin, path = "the argument", Path(root).expanduser()
    if not path.is_dir():
        raise ObjectNotFoundError(
            f"the {_LABEL[dataset]} data root {str(path)!r} (from {origin}) is not a directory. "
            + fix
        )
    return path


def _present(root: Path) -> list[str]:
    return sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))


def _missing(
    dataset: str, object_id: str, name: str, root: Path, looked: list[Path]
) -> ObjectNotFoundError:
    present = _present(root)
    known = (
        present
        if dataset == "bigbird"
        else sorted({*present, *OBJECT_SETS["ycb-train"], *OBJECT_SETS["paper"]})
    )
    listing = ", ".join(present[:12]) + (" ..." if len(present) > 12 else "") if present else "none"
    return ObjectNotFoundError(
        f"{_LABEL[dataset]} object {object_id!r} not found: looked in "
        f"{', '.join(str(p) for p in looked)}. Objects in {root}: {listing}."
        f"{suggest(name, known)} {_FIX[dataset].format(ids=name)}"
    )


def _find(dataset: str, object_id: str, name: str, root: Path, candidates: tuple[str, ...]) -> Path:
    folder = root / name
    if not folder.is_dir():
        raise _missing(dataset, object_id, name, root, [folder])
    for rel in candidates:
        path = folder / rel
        if path.is_file():
            return path
    raise _missing(dataset, object_id, name, root, [folder / rel for rel in candidates])


def find_ycb_mesh(object_id: str, root: str | os.PathLike[str] | None = None) -> Path:
    """The mesh file of YCB object ``object_id`` (``006_mustard_bottle``) in the data root.

    Args:
        object_id: YCB folder name ``<id>_<name>``.
        root: Data root; None reads ``$GRASP_TYPE_BENCH_YCB``.

    Raises:
        ObjectNotFoundError: root or object missing, with the paths looked in and the fix.
    """
    base = resolve_root("ycb", root, object_id)
    return _find("ycb", object_id, object_id, base, YCB_MESH_CANDIDATES)


def find_bigbird_mesh(name: str, root: str | os.PathLike[str] | None = None) -> Path:
    """The mesh file of BigBird object ``name`` (``advil_liqui_gels``) in the data root.

    Args:
        name: BigBird object folder name (without the ``bigbird/`` prefix).
        root: Data root; None reads ``$GRASP_TYPE_BENCH_BIGBIRD``.

    Raises:
        ObjectNotFoundError: root or object missing, with the paths looked in and the fix.
    """
    base = resolve_root("bigbird", root, f"bigbird/{name}")
    return _find("bigbird", f"bigbird/{name}", name, base, BIGBIRD_MESH_CANDIDATES)


def ycb_available(object_id: str, root: str | os.PathLike[str] | None = None) -> bool:
    """Whether the YCB mesh of ``object_id`` is present (never raises)."""
    try:
        find_ycb_mesh(object_id, root)
    except ObjectNotFoundError:
        return False
    return True
