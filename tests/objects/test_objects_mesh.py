"""Mesh loading and validation: bad meshes fail with clear messages."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_type_bench.objects import MeshError, load_mesh
from grasp_type_bench.objects.mesh import validate_mesh


def _write(mesh: trimesh.Trimesh, path: Path) -> Path:
    mesh.export(path)
    return path


def test_a_good_mesh_loads_in_metres(tmp_path: Path) -> None:
    path = _write(trimesh.creation.box((0.1, 0.05, 0.2)), tmp_path / "box.obj")
    mesh = load_mesh(path)
    assert mesh.extents == pytest.approx([0.1, 0.05, 0.2])
    assert mesh.volume == pytest.approx(0.001)


def test_millimetre_mesh_is_rejected_unless_scaled(tmp_path: Path) -> None:
    path = _write(trimesh.creation.box((100.0, 50.0, 200.0)), tmp_path / "mm.obj")
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    assert str(info.value) == (
        f"mesh {path} is 200 units across, larger than 1.0 m: the file is probably in "
        "millimetres or centimetres. Pass scale=0.001 (mm) or scale=0.01 (cm)."
    )
    assert load_mesh(path, scale=0.001).extents == pytest.approx([0.1, 0.05, 0.2])


def test_empty_mesh_is_rejected() -> None:
    with pytest.raises(MeshError, match=r"mesh empty.obj is empty: 0 vertices, 0 faces"):
        validate_mesh(trimesh.Trimesh(), "empty.obj")


def test_non_finite_vertices_are_rejected(tmp_path: Path) -> None:
    path = tmp_path / "nan.obj"
    path.write_text(
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv nan 0 0.1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"
    )
    with pytest.raises(MeshError, match=r"has 1 vertices with NaN or infinite coordinates"):
        load_mesh(path)


@pytest.mark.filterwarnings("ignore:invalid value encountered in divide:RuntimeWarning")
def test_flat_mesh_has_zero_volume(tmp_path: Path) -> None:
    flat = trimesh.Trimesh(
        vertices=[[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]], faces=[[0, 1, 2], [0, 2, 3]]
    )
    with pytest.raises(MeshError, match=r"encloses 0 m\^3 \(convex hull\).*flat or degenerate"):
        load_mesh(_write(flat, tmp_path / "flat.ply"))


def test_bad_scale_and_unreadable_file(tmp_path: Path) -> None:
    path = _write(trimesh.creation.box((0.1, 0.1, 0.1)), tmp_path / "box.stl")
    with pytest.raises(MeshError, match=r"scale must be a positive finite number, got -1"):
        load_mesh(path, scale=-1)
    with pytest.raises(MeshError, match=r"cannot read mesh .*missing\.obj"):
        load_mesh(tmp_path / "missing.obj")


def test_textured_scan_is_merged_along_seams(ycb_root: Path) -> None:
    from grasp_type_bench.objects import find_ycb_mesh

    raw = trimesh.load(
        find_ycb_mesh("006_mustard_bottle", ycb_root),
        force="mesh",
        process=False,
        skip_materials=True,
    )
    mesh = load_mesh(find_ycb_mesh("006_mustard_bottle", ycb_root))
    assert len(mesh.vertices) < len(raw.vertices)
    assert np.isfinite(mesh.vertices).all() and mesh.volume > 5e-4
