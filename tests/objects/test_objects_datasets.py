"""YCB and BigBird layout readers and the errors for missing roots and objects."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import trimesh

from grasp_type_bench.objects import (
    ObjectNotFoundError,
    find_bigbird_mesh,
    find_ycb_mesh,
    load_mesh,
    load_object,
)
from grasp_type_bench.paths import ENV_BIGBIRD, ENV_YCB

MUSTARD = "006_mustard_bottle"


def _copy_scan(ycb_root: Path, dest: Path) -> None:
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(ycb_root / MUSTARD / "google_16k" / "textured.obj", dest)


def test_ycb_reader_prefers_google_16k(ycb_root: Path) -> None:
    assert find_ycb_mesh(MUSTARD, ycb_root) == ycb_root / MUSTARD / "google_16k" / "textured.obj"


@pytest.mark.parametrize("fallback", ["tsdf", "poisson"])
def test_ycb_reader_falls_back_to_berkeley_meshes(
    ycb_root: Path, tmp_path: Path, fallback: str
) -> None:
    _copy_scan(ycb_root, tmp_path / MUSTARD / fallback / "textured.obj")
    if fallback == "poisson":  # tsdf is tried first: prove poisson is found when tsdf is absent
        assert not (tmp_path / MUSTARD / "tsdf").exists()
    path = find_ycb_mesh(MUSTARD, tmp_path)
    assert path == tmp_path / MUSTARD / fallback / "textured.obj"
    assert load_mesh(path).extents == pytest.approx([0.0972, 0.0666, 0.1913], abs=1.5e-3)


def test_ycb_root_from_environment(ycb_root: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_YCB, str(ycb_root))
    assert find_ycb_mesh(MUSTARD).is_file()


def test_missing_ycb_root_names_the_variable_and_the_fix(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_YCB, raising=False)
    with pytest.raises(ObjectNotFoundError) as info:
        load_object(MUSTARD)
    assert str(info.value) == (
        "the YCB data root is not set (needed for '006_mustard_bottle'): looked for an argument "
        "and $GRASP_TYPE_BENCH_YCB. Fetch it with `grasp-type-bench download ycb --objects "
        "006_mustard_bottle --dest DIR` and `export GRASP_TYPE_BENCH_YCB=DIR`, "
        "or pass ycb_root=DIR."
    )


def test_ycb_root_that_is_not_a_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_YCB, str(tmp_path / "nowhere"))
    with pytest.raises(
        ObjectNotFoundError,
        match=r"data root '.*nowhere' \(from \$GRASP_TYPE_BENCH_YCB\) is not a directory",
    ):
        find_ycb_mesh(MUSTARD)


def test_missing_object_lists_what_is_there_with_did_you_mean(
    ycb_root: Path, tmp_path: Path
) -> None:
    _copy_scan(ycb_root, tmp_path / MUSTARD / "google_16k" / "textured.obj")
    with pytest.raises(ObjectNotFoundError) as info:
        find_ycb_mesh("006_mustard_botle", tmp_path)
    text = str(info.value)
    assert text.startswith(
        f"YCB object '006_mustard_botle' not found: looked in {tmp_path / '006_mustard_botle'}. "
        f"Objects in {tmp_path}: 006_mustard_bottle. Did you mean '006_mustard_bottle'"
    )
    assert text.endswith(
        "Fetch it with `grasp-type-bench download ycb --objects 006_mustard_botle --dest DIR` and "
        "`export GRASP_TYPE_BENCH_YCB=DIR`, or pass ycb_root=DIR."
    )


def test_object_folder_without_a_mesh_lists_every_file_tried(tmp_path: Path) -> None:
    (tmp_path / MUSTARD / "google_16k").mkdir(parents=True)
    with pytest.raises(ObjectNotFoundError) as info:
        find_ycb_mesh(MUSTARD, tmp_path)
    for rel in ("google_16k/textured.obj", "tsdf/textured.obj", "poisson/nontextured.ply"):
        assert str(tmp_path / MUSTARD / rel) in str(info.value)


def _bigbird_root(ycb_root: Path, tmp_path: Path) -> Path:
    """A BigBird-layout root (<name>/meshes/poisson.ply) made from the YCB mustard scan."""
    root = tmp_path / "bigbird"
    (root / "french_mustard" / "meshes").mkdir(parents=True)
    mesh = load_mesh(ycb_root / MUSTARD / "google_16k" / "textured.obj")
    mesh.export(root / "french_mustard" / "meshes" / "poisson.ply")
    return root


def test_bigbird_reader_and_load(ycb_root: Path, tmp_path: Path, cheap, monkeypatch) -> None:
    root = _bigbird_root(ycb_root, tmp_path)
    assert (
        find_bigbird_mesh("french_mustard", root)
        == root / "french_mustard" / "meshes" / "poisson.ply"
    )
    monkeypatch.setenv(ENV_BIGBIRD, str(root))
    asset = load_object("bigbird/french_mustard", cache_dir=tmp_path / "cache", coacd_params=cheap)
    assert asset.entry.source == "bigbird"
    assert asset.extents == pytest.approx([0.0972, 0.0666, 0.1913], abs=1.5e-3)
    # No mass list for BigBird: volume x 100 kg/m^3.
    assert asset.mass == pytest.approx(asset.provenance["volume_m3"] * 100.0)
    assert asset.mass_source == "volume x 100 kg/m^3"


def test_missing_bigbird_object(ycb_root: Path, tmp_path: Path) -> None:
    root = _bigbird_root(ycb_root, tmp_path)
    with pytest.raises(ObjectNotFoundError) as info:
        load_object("bigbird/french_mustar", bigbird_root=root)
    text = str(info.value)
    assert "BigBird object 'bigbird/french_mustar' not found" in text
    assert "Did you mean 'french_mustard'?" in text and ENV_BIGBIRD in text


def test_bigbird_ply_in_millimetres_needs_a_scale(tmp_path: Path, cheap) -> None:
    root = tmp_path / "bb"
    (root / "box" / "meshes").mkdir(parents=True)
    trimesh.creation.box((80.0, 60.0, 120.0)).export(root / "box" / "meshes" / "poisson.ply")
    from grasp_type_bench.objects import MeshError

    with pytest.raises(MeshError, match=r"larger than 1\.0 m"):
        load_object("bigbird/box", bigbird_root=root, cache_dir=tmp_path / "c", coacd_params=cheap)
    asset = load_object(
        "bigbird/box", bigbird_root=root, cache_dir=tmp_path / "c", coacd_params=cheap, scale=0.001
    )
    assert asset.extents == pytest.approx([0.08, 0.06, 0.12], abs=1e-6)
