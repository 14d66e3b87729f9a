"""The YCB downloader end to end against a real HTTP server on loopback."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from download_server import mesh_archive, serve, tgz

from grasp_type_bench.objects import DownloadError, find_ycb_mesh, load_mesh
from grasp_type_bench.objects.download import download_ycb


@pytest.fixture()
def server(tmp_path: Path) -> Iterator[tuple[str, Path, list]]:
    """(base URL, served folder, request log): google_16k for 006, only berkeley for 001."""
    with serve(tmp_path / "www") as srv:
        srv.put(
            "google/006_mustard_bottle_google_16k.tgz",
            mesh_archive("006_mustard_bottle", "google_16k"),
        )
        srv.put("google/025_mug_google_16k.tgz", mesh_archive("025_mug", "google_16k"))
        srv.put(
            "berkeley/001_chips_can/001_chips_can_berkeley_meshes.tgz",
            mesh_archive("001_chips_can", "poisson"),
        )
        srv.put("google/003_cracker_box_google_16k.tgz", b"not a tarball")
        srv.put("google/004_sugar_box_google_16k.tgz", tgz({"../evil.txt": b"x"}))
        srv.write_sums()
        yield srv.base, srv.www, srv.log


def test_download_verifies_unpacks_and_is_idempotent(server, tmp_path: Path) -> None:
    base, www, log = server
    dest = tmp_path / "ycb"
    (result,) = download_ycb(["006_mustard_bottle"], dest, base_url=base)
    assert (result.status, result.kind, result.verified) == ("downloaded", "google_16k", True)
    archive = www / "google" / "006_mustard_bottle_google_16k.tgz"
    assert result.sha256 == hashlib.sha256(archive.read_bytes()).hexdigest()
    mesh = load_mesh(find_ycb_mesh("006_mustard_bottle", dest))  # the official layout, readable
    assert mesh.extents.max() == pytest.approx(0.191, abs=1e-3)
    assert not list((dest / ".downloads").glob("*.part"))
    n = len(log)
    (again,) = download_ycb(["006_mustard_bottle"], dest, base_url=base)
    assert again.status == "present" and again.sha256 == result.sha256
    assert len(log) == n  # nothing fetched


def test_checksum_mismatch_is_rejected_and_the_file_removed(server, tmp_path: Path) -> None:
    base, _, _ = server
    rel = "google/006_mustard_bottle_google_16k.tgz"
    with pytest.raises(DownloadError) as info:
        download_ycb(
            ["006_mustard_bottle"], tmp_path / "ycb", base_url=base, checksums={rel: "0" * 64}
        )
    assert str(info.value).startswith(
        f"checksum mismatch for {base}/{rel}: expected SHA-256 {'0' * 64}, got "
    )
    assert not (tmp_path / "ycb" / "006_mustard_bottle").exists()
    assert not list((tmp_path / "ycb" / ".downloads").glob("*.part"))


def test_partial_download_resumes_with_a_range_request(server, tmp_path: Path) -> None:
    base, www, log = server
    data = (www / "google" / "025_mug_google_16k.tgz").read_bytes()
    dest = tmp_path / "ycb"
    (dest / ".downloads").mkdir(parents=True)
    (dest / ".downloads" / "025_mug_google_16k.tgz.part").write_bytes(data[: len(data) // 2])
    (result,) = download_ycb(["025_mug"], dest, base_url=base)
    assert result.status == "resumed" and result.verified
    assert ("/google/025_mug_google_16k.tgz", f"bytes={len(data) // 2}-") in log
    assert (dest / "025_mug" / "google_16k" / "textured.obj").is_file()


def test_object_without_google_scan_falls_back_to_berkeley(server, tmp_path: Path) -> None:
    base, _, _ = server
    (result,) = download_ycb(["001_chips_can"], tmp_path / "ycb", base_url=base)
    assert result.kind == "berkeley"
    assert find_ycb_mesh("001_chips_can", tmp_path / "ycb").parts[-2:] == (
        "poisson",
        "textured.obj",
    )


def test_object_missing_on_the_server(server, tmp_path: Path) -> None:
    base, _, _ = server
    with pytest.raises(
        DownloadError,
        match=r"no archive found for '002_master_chef_can': tried .*google/002_master_chef_can_"
        r"google_16k\.tgz, .*berkeley/002_master_chef_can/002_master_chef_can_berkeley_meshes\.tgz "
        r"\(HTTP 404\)",
    ):
        download_ycb(["002_master_chef_can"], tmp_path / "ycb", base_url=base)


def test_cli_download_subprocess_with_base_url_from_env(server, tmp_path: Path) -> None:
    base, _, _ = server
    env = {**os.environ, "GRASP_TYPE_BENCH_YCB_URL": base}
    cmd = [
        sys.executable,
        "-m",
        "grasp_type_bench.cli",
        "download",
        "ycb",
        "--objects",
        "006_mustard_bottle",
        "001_chips_can",
        "--dest",
        str(tmp_path / "ycb"),
    ]
    proc = subprocess.run(
        cmd, capture_output=True, text=True, env=env, timeout=120, stdin=subprocess.DEVNULL
    )
    assert proc.returncode == 0, proc.stderr
    assert (
        "006_mustard_bottle" in proc.stdout
        and "downloaded" in proc.stdout
        and "verified" in proc.stdout
    )
    assert f"export GRASP_TYPE_BENCH_YCB={tmp_path / 'ycb'}" in proc.stdout
    again = subprocess.run(
        cmd, capture_output=True, text=True, env=env, timeout=120, stdin=subprocess.DEVNULL
    )
    assert again.returncode == 0 and again.stdout.count("present") == 2
    bad = subprocess.run(
        [*cmd[:6], "6_mustard"], capture_output=True, text=True, env=env, timeout=120
    )
    assert bad.returncode == 1 and "'6_mustard' is not a YCB object id" in bad.stderr


@pytest.mark.parametrize(
    ("object_id", "message"),
    [
        (
            "003_cracker_box",
            r"archive 003_cracker_box_google_16k\.tgz\.part is not a readable \.tgz",
        ),
        (
            "004_sugar_box",
            r"archive 004_sugar_box_google_16k\.tgz\.part has an unsafe member '\.\./evil\.txt'",
        ),
    ],
)
def test_bad_archives_are_refused_and_not_kept(
    server, tmp_path: Path, object_id: str, message: str
) -> None:
    base, _, _ = server
    with pytest.raises(DownloadError, match=message):
        download_ycb([object_id], tmp_path / "ycb", base_url=base)
    assert not list((tmp_path / "ycb" / ".downloads").glob("*.part"))
    assert not (tmp_path / "evil.txt").exists() and not (tmp_path / "ycb" / object_id).exists()
