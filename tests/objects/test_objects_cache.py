"""The decomposition cache: hits, misses on any parameter, corruption detection, concurrency."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_type_bench.objects import load_object
from grasp_type_bench.objects.cache import read_entry


def _l_block(scale: float = 1.0) -> trimesh.Trimesh:
    """A watertight L-shaped block (10 x 8 x 3 cm): non-convex, so CoACD cuts it (fast)."""
    outline = np.array([(0, 0), (10, 0), (10, 2), (2, 2), (2, 8), (0, 8)], float) * 0.01 * scale
    return trimesh.creation.extrude_triangulation(
        outline, np.array([(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)]), 0.03
    )


@pytest.fixture()
def root(tmp_path: Path) -> Path:
    """A BigBird-layout root holding one non-convex mesh, so no dataset is needed."""
    folder = tmp_path / "bigbird" / "mug" / "meshes"
    folder.mkdir(parents=True)
    _l_block().export(folder / "poisson.ply")
    return tmp_path / "bigbird"


def _entries(cache: Path) -> list[Path]:
    return sorted((cache / "objects").glob("*.npz"))


def test_second_load_hits_and_returns_the_same_asset(root: Path, tmp_path: Path, cheap) -> None:
    cache = tmp_path / "cache"
    first = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    second = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    assert first.provenance["cache"] == "miss" and second.provenance["cache"] == "hit"
    assert len(_entries(cache)) == 1
    assert np.array_equal(first.vertices, second.vertices)
    assert len(first.hulls) == len(second.hulls) > 1
    for (v1, f1), (v2, f2) in zip(first.hulls, second.hulls, strict=True):
        assert np.array_equal(v1, v2) and np.array_equal(f1, f2)
    assert np.array_equal(first.inertia, second.inertia)
    assert np.array_equal(first.resting_poses, second.resting_poses)
    assert second.provenance["coacd_params"] == cheap.to_dict()


@pytest.mark.parametrize(
    "change", [{"seed": 1}, {"threshold": 0.25}, {"max_convex_hull": 3, "merge": True}]
)
def test_changing_a_parameter_misses(root: Path, tmp_path: Path, cheap, change: dict) -> None:
    cache = tmp_path / "cache"
    load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    other = dataclasses.replace(cheap, **change)
    asset = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=other)
    assert asset.provenance["cache"] == "miss"
    assert len(_entries(cache)) == 2


def test_changing_the_scale_or_the_mesh_misses(root: Path, tmp_path: Path, cheap) -> None:
    cache = tmp_path / "cache"
    load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    scaled = load_object(
        "bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap, scale=1.1
    )
    assert scaled.provenance["cache"] == "miss"
    _l_block(scale=1.01).export(root / "mug" / "meshes" / "poisson.ply")  # another mesh
    assert (
        load_object(
            "bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap
        ).provenance["cache"]
        == "miss"
    )


def test_truncated_entry_is_detected_and_rebuilt(root: Path, tmp_path: Path, cheap) -> None:
    cache = tmp_path / "cache"
    good = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    (entry,) = _entries(cache)
    entry.write_bytes(entry.read_bytes()[: entry.stat().st_size // 2])
    with pytest.warns(UserWarning, match="corrupt cache entry"):
        rebuilt = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    assert rebuilt.provenance["cache"] == "miss"
    assert np.array_equal(rebuilt.hulls[0][0], good.hulls[0][0])
    assert (
        load_object(
            "bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap
        ).provenance["cache"]
        == "hit"
    )


def test_edited_array_fails_the_checksum_and_is_rebuilt(root: Path, tmp_path: Path, cheap) -> None:
    cache = tmp_path / "cache"
    load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    (entry,) = _entries(cache)
    with np.load(entry) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["mass"] = np.array(99.0)  # a valid file whose content no longer matches its manifest
    np.savez(entry, **arrays)
    with pytest.warns(UserWarning, match="fails its checksum"):
        rebuilt = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    assert rebuilt.provenance["cache"] == "miss" and rebuilt.mass < 1.0


def _rewrite_manifest(entry: Path, **changes: object) -> None:
    with np.load(entry) as data:
        arrays = {k: data[k] for k in data.files}
    manifest = json.loads(str(arrays["manifest"]))
    for key, value in changes.items():
        if value is None:
            manifest.pop(key, None)
        else:
            manifest[key] = value
    arrays["manifest"] = np.array(json.dumps(manifest))
    np.savez(entry, **arrays)


@pytest.mark.parametrize(
    "edit",
    [
        "provenance",  # an edited mesh hash in the provenance (it feeds the records' asset hashes)
        "mass_source",
        "payload",
        "entry_sha256",  # the checksum itself removed
    ],
)
def test_an_edited_manifest_fails_the_checksum_and_is_rebuilt(
    root: Path, tmp_path: Path, cheap, edit: str
) -> None:
    cache = tmp_path / "cache"
    good = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    (entry,) = _entries(cache)
    with np.load(entry) as data:
        manifest = json.loads(str(data["manifest"]))
    changes: dict[str, object] = {
        "provenance": {**manifest["provenance"], "mesh_sha256": "0" * 64},
        "mass_source": {"mass_source": "edited"},
        "payload": {"payload": {**manifest["payload"], "scale": 2.0}},
        "entry_sha256": {"entry_sha256": None},
    }[edit]
    if edit == "provenance":
        changes = {"provenance": changes}
    _rewrite_manifest(entry, **changes)
    with pytest.warns(UserWarning, match="fails its checksum; rebuilding it"):
        rebuilt = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    assert rebuilt.provenance["cache"] == "miss"
    assert rebuilt.provenance["mesh_sha256"] == good.provenance["mesh_sha256"] != "0" * 64
    assert rebuilt.mass_source == good.mass_source
    hit = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    assert hit.provenance["cache"] == "hit"


@pytest.mark.parametrize("kind", ["directory", "fifo", "dangling-link", "lock-directory"])
def test_a_non_file_at_the_entry_is_rebuilt(root: Path, tmp_path: Path, cheap, kind: str) -> None:
    import os

    cache = tmp_path / "cache"
    load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    (entry,) = _entries(cache)
    target = entry.with_name(entry.name + ".lock") if kind == "lock-directory" else entry
    target.unlink()
    if kind in ("directory", "lock-directory"):
        target.mkdir()
        (target / "inside.txt").write_text("x")
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target.symlink_to(tmp_path / "nowhere.npz")
    if kind == "lock-directory":  # the entry itself is fine: a hit, then a rebuild still works
        entry.unlink()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rebuilt = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    assert rebuilt.provenance["cache"] == "miss"
    if kind != "lock-directory":
        assert any("is not a regular file; rebuilding it" in str(w.message) for w in caught)
    assert entry.is_file() and not entry.is_symlink()
    assert entry.with_name(entry.name + ".lock").is_file()
    assert (
        load_object(
            "bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap
        ).provenance["cache"]
        == "hit"
    )


_WORKER = """
import json, os, sys, time
from grasp_type_bench.objects import CoacdParams, load_object
params = CoacdParams(**json.loads(sys.argv[3]))
print("ready", flush=True)
while not os.path.exists(sys.argv[4]):  # start building at the same moment as the other process
    time.sleep(0.005)
root, cache = sys.argv[1], sys.argv[2]
asset = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=params)
print(json.dumps({"hulls": len(asset.hulls), "sum": float(sum(v.sum() for v, _ in asset.hulls)),
                  "cache": asset.provenance["cache"]}))
"""


def test_two_processes_building_at_once_build_it_once_and_both_end_with_a_good_cache(
    root: Path, tmp_path: Path, cheap
) -> None:
    cache = tmp_path / "cache"
    go = tmp_path / "go"
    args = [
        sys.executable,
        "-c",
        _WORKER,
        str(root),
        str(cache),
        json.dumps(cheap.to_dict()),
        str(go),
    ]
    procs = [
        subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    for proc in procs:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    go.touch()
    outs = [p.communicate(timeout=120) for p in procs]
    for proc, (_, err) in zip(procs, outs, strict=True):
        assert proc.returncode == 0, err
    results = [json.loads(out.strip().splitlines()[-1]) for out, _ in outs]
    # one process built the entry under the lock; the other waited for it and read it
    assert sorted(r.pop("cache") for r in results) == ["hit", "miss"]
    assert results[0] == results[1]
    (entry,) = _entries(cache)  # one entry, no temporary files left behind
    assert not list((cache / "objects").glob(".*"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        asset = load_object("bigbird/mug", bigbird_root=root, cache_dir=cache, coacd_params=cheap)
    assert asset.provenance["cache"] == "hit" and len(asset.hulls) == results[0]["hulls"]
    assert read_entry(entry, asset.provenance["cache_key"]) is not None
