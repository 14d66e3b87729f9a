"""Load, validate and repair object meshes.

Scans come as textured OBJ/PLY files whose vertices are duplicated along texture seams; the loader
reads geometry only, merges coincident vertices and drops degenerate faces. Validation rejects
meshes that would silently break the simulation: no faces, non-finite vertices, zero volume, or a
size that says the file is in millimetres (anything larger than 1 m is an error unless the caller
gives an explicit scale).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import trimesh

from grasp_type_bench.objects.cache import file_sha256  # re-exported: the one file hash
from grasp_type_bench.objects.errors import MeshError

__all__ = ["MAX_OBJECT_SIZE", "MIN_OBJECT_VOLUME", "file_sha256", "load_mesh", "validate_mesh"]

#: Largest bounding-box edge of a graspable object [m]; larger means wrong units (mm, cm).
MAX_OBJECT_SIZE = 1.0
#: Smallest enclosed volume accepted [m^3] (1 cm^3): below it the mesh is flat or degenerate.
MIN_OBJECT_VOLUME = 1e-6


def validate_mesh(mesh: trimesh.Trimesh, source: str, scale_given: bool = False) -> None:
    """Raise :class:`MeshError` if ``mesh`` cannot be a graspable object.

    Args:
        mesh: The mesh, already scaled to metres.
        source: Where it came from (a path or an id), quoted in the message.
        scale_given: Whether the caller chose the scale; then the size check is skipped.

    Raises:
        MeshError: empty, non-finite, too large (wrong units) or zero volume.
    """
    if len(mesh.faces) == 0 or len(mesh.vertices) < 4:
        raise MeshError(
            f"mesh {source} is empty: {len(mesh.vertices)} vertices, {len(mesh.faces)} faces "
            "(need a closed surface with at least 4 vertices)."
        )
    bad = int((~np.isfinite(mesh.vertices)).any(axis=1).sum())
    if bad:
        raise MeshError(f"mesh {source} has {bad} vertices with NaN or infinite coordinates.")
    extent = float(np.max(mesh.extents))
    if extent > MAX_OBJECT_SIZE and not scale_given:
        raise MeshError(
            f"mesh {source} is {extent:.4g} units across, larger than {MAX_OBJECT_SIZE} m: "
            "the file "
            "is probably in millimetres or centimetres. Pass scale=0.001 (mm) or scale=0.01 (cm)."
        )
    volume = _enclosed_volume(mesh)
    if volume < MIN_OBJECT_VOLUME:
        raise MeshError(
            f"mesh {source} encloses {volume:.3g} m^3 (convex hull), less than "
            f"{MIN_OBJECT_VOLUME:g} m^3: it is flat or degenerate "
            "(or in the wrong units; pass scale)."
        )


def _enclosed_volume(mesh: trimesh.Trimesh) -> float:
    # Scans are rarely watertight; the convex hull's volume is a robust test for "not flat".
    try:
        return float(mesh.convex_hull.volume)
    except Exception:  # qhull fails on coplanar or collinear points
        return 0.0


def repair(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Merge seam vertices, drop degenerate/duplicate faces and loose vertices, fix normals."""
    mesh = mesh.copy()
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if mesh.is_watertight:
        trimesh.repair.fix_normals(mesh)
    return mesh


def load_mesh(path: str | os.PathLike[str], scale: float | None = None) -> trimesh.Trimesh:
    """Load a mesh file as one repaired, validated triangle mesh in metres.

    Args:
        path: OBJ, PLY, STL or any format trimesh reads.
        scale: Factor to metres (0.001 for millimetres); None means the file is in metres.

    Raises:
        MeshError: the file cannot be read or the mesh is invalid (see :func:`validate_mesh`).
    """
    path = Path(path)
    if scale is not None and not (np.isfinite(scale) and scale > 0.0):
        raise MeshError(f"scale must be a positive finite number, got {scale!r}.")
    try:
        loaded = trimesh.load(path, force="mesh", skip_materials=True, process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise MeshError(f"cannot read mesh {path}: {exc}") from exc
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(f"mesh {path} holds no triangles (got {type(loaded).__name__}).")
    if len(loaded.vertices) and not np.isfinite(loaded.vertices).all():
        validate_mesh(loaded, str(path))  # reports the non-finite vertices before repair hides them
    mesh = repair(loaded)
    if scale is not None:
        mesh.apply_scale(scale)
    validate_mesh(mesh, str(path), scale_given=scale is not None)
    return mesh
