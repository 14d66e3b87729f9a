"""Mesh loading and validation: bad meshes fail with clear messages."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_type_bench.objects import MeshError, load_mesh, load_object
from grasp_type_bench.objects.mesh import check_mass, open_share, validate_mesh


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


# ------------------------------------------------------------------ fragments and far offsets
MUSTARD = "006_mustard_bottle"


def _scan(ycb_root: Path) -> trimesh.Trimesh:
    from grasp_type_bench.objects import find_ycb_mesh

    raw = trimesh.load(
        find_ycb_mesh(MUSTARD, ycb_root), force="mesh", process=False, skip_materials=True
    )
    assert isinstance(raw, trimesh.Trimesh)
    return raw


def _as_mustard(mesh: trimesh.Trimesh, root: Path) -> Path:
    """A YCB data root whose mustard bottle is ``mesh`` (official layout)."""
    path = root / MUSTARD / "google_16k" / "textured.obj"
    path.parent.mkdir(parents=True)
    mesh.export(path)
    return path


def test_half_of_the_mustard_scan_is_refused_at_load(ycb_root: Path, tmp_path: Path) -> None:
    raw = _scan(ycb_root)
    half = trimesh.Trimesh(raw.vertices, raw.faces[: len(raw.faces) // 2], process=False)
    path = _as_mustard(half, tmp_path / "ycb")
    with pytest.raises(MeshError) as info:
        load_object(MUSTARD, ycb_root=tmp_path / "ycb", cache_dir=tmp_path / "cache")
    assert str(info.value).startswith(f"mesh {path} is not a closed surface: 1")
    assert "of its area is open" in str(info.value) and "use the complete mesh file" in str(
        info.value
    )
    assert not (tmp_path / "cache" / "objects").exists() or not any(
        (tmp_path / "cache" / "objects").glob("*.npz")
    )


def test_a_closed_fragment_with_the_full_mass_is_refused(ycb_root: Path, tmp_path: Path) -> None:
    # 1.2 % of the bottle's volume (a closed piece of it) keeping the dataset's 603 g
    raw = _scan(ycb_root)
    piece = raw.copy()
    piece.apply_scale(0.012 ** (1 / 3))
    path = _as_mustard(piece, tmp_path / "ycb")
    with pytest.raises(MeshError) as info:
        load_object(MUSTARD, ycb_root=tmp_path / "ycb", cache_dir=tmp_path / "cache")
    message = str(info.value)
    assert message.startswith(f"mesh {path} encloses 7.3") and "stated mass 0.603 kg" in message
    assert "outside the plausible [1.2, 22600] kg/m^3 (air to osmium)" in message
    assert "fragment of the object" in message


def test_a_mesh_far_from_its_origin_is_refused(ycb_root: Path, tmp_path: Path) -> None:
    raw = _scan(ycb_root)
    raw.apply_translation([100.0, 0.0, 0.0])
    path = _as_mustard(raw, tmp_path / "ycb")
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    message = str(info.value)
    assert message.startswith(f"mesh {path} has vertices 100 m from its origin (bounds [99.93")
    assert "farther than 1 m: the object frame must be at the object" in message


def test_synthetic_fragments_and_offsets() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    validate_mesh(sphere, "sphere")
    check_mass(sphere, 0.3, "sphere")
    shell = trimesh.Trimesh(sphere.vertices, sphere.faces[sphere.triangles_center[:, 2] > 0])
    assert open_share(shell) == pytest.approx(0.5, abs=0.02)
    with pytest.raises(MeshError, match=r"mesh shell is not a closed surface: 5\d\.\d% of its"):
        validate_mesh(shell, "shell")
    with pytest.raises(MeshError, match=r"density of 5\.7\d+e\+05 kg/m\^3, outside"):
        check_mass(sphere, 300.0, "sphere")  # 300 kg in a 5 cm ball
    with pytest.raises(MeshError, match=r"density of 0\.5\d+ kg/m\^3, outside"):
        check_mass(sphere, 0.00027, "sphere")  # lighter than air
    moved = sphere.copy()
    moved.apply_translation([0.0, 0.0, 1.2])
    with pytest.raises(MeshError, match=r"has vertices 1\.25 m from its origin"):
        validate_mesh(moved, "moved")
    moved.apply_translation([0.0, 0.0, -0.4])
    validate_mesh(moved, "near")  # 0.85 m: still allowed


def test_every_builtin_object_passes_the_checks() -> None:
    from grasp_type_bench.objects import builtin, catalog

    for object_id, entry in catalog().items():
        if entry.source != "builtin":
            continue
        mesh = trimesh.util.concatenate(builtin.build_parts(entry.dataset_name))
        validate_mesh(mesh, object_id)
        if entry.mass is not None:
            check_mass(mesh, entry.mass, object_id)
