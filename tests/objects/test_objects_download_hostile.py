"""The downloader against hostile or broken servers and archives (a real loopback HTTP server):
tar filter, size and member limits, a total deadline, resume after a dropped connection, archives
without meshes, the offline error, checksum sources and HTTPS."""

from __future__ import annotations

import gzip
import hashlib
import io
import json
import os
import socket
import stat
import tarfile
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest
from download_server import Server, mesh_archive, serve, tgz

from grasp_type_bench import paths
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.objects import DownloadError, checksums
from grasp_type_bench.objects import download as dl
from grasp_type_bench.objects.download import (
    LEGACY_BASE_URL,
    OFFICIAL_BASE_URL,
    DownloadLimits,
    download_ycb,
)
from grasp_type_bench.objects.http_get import _NoDowngrade

MUG = "025_mug"
MUG_REL = "google/025_mug_google_16k.tgz"


@pytest.fixture()
def srv(tmp_path: Path) -> Iterator[Server]:
    with serve(tmp_path / "www") as server:
        server.put(MUG_REL, mesh_archive(MUG, "google_16k"))
        yield server


def _get(server: Server, dest: Path, **kwargs: object) -> list[dl.DownloadResult]:
    return download_ycb([MUG], dest, base_url=server.base, **kwargs)  # type: ignore[arg-type]


def _no_parts(dest: Path) -> bool:
    return (
        not list((dest / ".downloads").glob("*.part")) if (dest / ".downloads").exists() else True
    )


# ------------------------------------------------------------------ tar filter (PEP 706 "data")
def test_setuid_bits_foreign_owners_and_closed_folders_are_not_kept(
    srv: Server, tmp_path: Path
) -> None:
    mesh = mesh_archive(MUG, "google_16k")
    with tarfile.open(fileobj=io.BytesIO(mesh)) as tar:
        obj = tar.extractfile(f"{MUG}/google_16k/textured.obj").read()  # type: ignore[union-attr]
    hostile = tgz(
        {f"{MUG}/google_16k/textured.obj": obj, f"{MUG}/google_16k/run.sh": b"#!/bin/sh\n"},
        infos={
            f"{MUG}/google_16k": {"type": tarfile.DIRTYPE, "mode": 0o000, "uid": 4242},
            f"{MUG}/google_16k/textured.obj": {"mode": 0o6777, "uid": 4242, "gid": 4242},
            f"{MUG}/google_16k/run.sh": {"mode": 0o4755, "uname": "root", "gname": "wheel"},
        },
    )
    srv.put(MUG_REL, hostile)
    dest = tmp_path / "ycb"
    (result,) = _get(srv, dest)
    assert result.status == "downloaded"
    folder = dest / MUG / "google_16k"
    assert stat.S_IMODE(folder.stat().st_mode) & 0o700 == 0o700  # usable, not 000
    for name in ("textured.obj", "run.sh"):
        st = (folder / name).stat()
        assert stat.S_IMODE(st.st_mode) & 0o7022 == 0, oct(st.st_mode)  # no s-bits, no go+w
        assert st.st_uid == os.geteuid() and st.st_gid == os.getegid()


@pytest.mark.parametrize(
    ("files", "infos", "unsafe"),
    [
        ({}, {f"{MUG}/google_16k/link": {"type": tarfile.SYMTYPE, "linkname": "/etc"}}, "link"),
        ({}, {f"{MUG}/hard": {"type": tarfile.LNKTYPE, "linkname": "/etc/passwd"}}, "hard"),
        ({}, {f"{MUG}/dev": {"type": tarfile.CHRTYPE}}, "dev"),
        ({"/abs.txt": b"x"}, {}, "/abs.txt"),
        ({"other_object/google_16k/textured.obj": b"x"}, {}, "other_object/google_16k"),
    ],
)
def test_links_devices_and_foreign_paths_are_refused(
    srv: Server, tmp_path: Path, files: dict, infos: dict, unsafe: str
) -> None:
    srv.put(MUG_REL, tgz({f"{MUG}/google_16k/textured.obj": b"v 0 0 0\n", **files}, infos=infos))
    with pytest.raises(DownloadError, match=rf"has an unsafe member '[^']*{unsafe}[^']*'"):
        _get(srv, tmp_path / "ycb")
    assert not (tmp_path / "ycb" / MUG).exists() and _no_parts(tmp_path / "ycb")


# ------------------------------------------------------------------ size and member limits
def test_an_archive_inflating_past_the_limit_is_refused(srv: Server, tmp_path: Path) -> None:
    srv.put(MUG_REL, tgz({f"{MUG}/google_16k/textured.obj": bytes(3_000_000)}))  # ~3 kB packed
    with pytest.raises(DownloadError, match=r"unpacks to more than 1000000 bytes; refused"):
        _get(srv, tmp_path / "ycb", limits=DownloadLimits(max_unpacked_bytes=1_000_000))
    assert not (tmp_path / "ycb" / MUG).exists() and _no_parts(tmp_path / "ycb")


def test_a_member_declaring_gigabytes_is_refused_at_its_header(srv: Server, tmp_path: Path) -> None:
    header = tarfile.TarInfo(f"{MUG}/google_16k/textured.obj")
    header.size = 3 << 30  # 3 GiB declared, 0 bytes sent: refused before any data is read
    srv.put(MUG_REL, gzip.compress(header.tobuf()))
    start = time.monotonic()
    with pytest.raises(DownloadError, match=r"unpacks to more than 1073741824 bytes; refused"):
        _get(srv, tmp_path / "ycb")
    assert time.monotonic() - start < 5


def test_too_many_members_are_refused(srv: Server, tmp_path: Path) -> None:
    files = {f"{MUG}/google_16k/f{i}.txt": b"" for i in range(1001)}
    srv.put(MUG_REL, tgz({f"{MUG}/google_16k/textured.obj": b"v 0 0 0\n", **files}))
    with pytest.raises(DownloadError, match=r"has more than 1000 members; refused"):
        _get(srv, tmp_path / "ycb")


def test_an_archive_over_the_size_limit_is_refused_before_download(
    srv: Server, tmp_path: Path
) -> None:
    size = len((srv.www / MUG_REL).read_bytes())
    with pytest.raises(DownloadError, match=rf"is {size} bytes, more than the 1000 allowed"):
        _get(srv, tmp_path / "ycb", limits=DownloadLimits(max_archive_bytes=1000))
    assert _no_parts(tmp_path / "ycb")
    srv.behaviour.no_length.add(f"/{MUG_REL}")  # no Content-Length: cut off while streaming
    with pytest.raises(DownloadError, match=r"sent more than the 1000 bytes allowed; refused"):
        _get(srv, tmp_path / "ycb", limits=DownloadLimits(max_archive_bytes=1000))
    assert _no_parts(tmp_path / "ycb")


def test_a_huge_checksum_file_is_not_read_whole(srv: Server, tmp_path: Path) -> None:
    srv.put("SHA256SUMS", b"0" * (2 << 20))
    with pytest.raises(DownloadError, match=r"SHA256SUMS is 2097152 bytes, more than the 1048576"):
        _get(srv, tmp_path / "ycb")


# ------------------------------------------------------------------ deadline, drops, resume
def test_a_trickling_server_hits_the_total_deadline(srv: Server, tmp_path: Path) -> None:
    srv.behaviour.trickle.add(f"/{MUG_REL}")  # 20 bytes/s: each read succeeds, never finishes
    start = time.monotonic()
    with pytest.raises(DownloadError, match=r"did not finish within its 1\.5 s deadline"):
        _get(srv, tmp_path / "ycb", limits=DownloadLimits(timeout=5.0, deadline=1.5))
    assert time.monotonic() - start < 5.0
    part = tmp_path / "ycb" / ".downloads" / "025_mug_google_16k.tgz.part"
    assert part.is_file() and 5 < part.stat().st_size < 100  # kept: a rerun resumes it


def test_a_dropped_connection_is_resumed_with_a_range_request(srv: Server, tmp_path: Path) -> None:
    size = len((srv.www / MUG_REL).read_bytes())
    srv.behaviour.drop_first.add(f"/{MUG_REL}")
    (result,) = _get(srv, tmp_path / "ycb")
    assert result.status == "resumed"
    archive_gets = [entry for entry in srv.log if entry[0] == f"/{MUG_REL}"]
    assert archive_gets == [(f"/{MUG_REL}", None), (f"/{MUG_REL}", f"bytes={size // 2}-")]
    assert (tmp_path / "ycb" / MUG / "google_16k" / "textured.obj").is_file()


def test_without_retries_the_part_is_kept_and_the_next_run_resumes(
    srv: Server, tmp_path: Path
) -> None:
    size = len((srv.www / MUG_REL).read_bytes())
    srv.behaviour.drop_first.add(f"/{MUG_REL}")
    dest = tmp_path / "ycb"
    with pytest.raises(DownloadError) as info:
        _get(srv, dest, limits=DownloadLimits(retries=0))
    part = dest / ".downloads" / "025_mug_google_16k.tgz.part"
    assert str(info.value) == (
        f"GET {srv.base}/{MUG_REL}: the connection dropped after {size // 2} of {size} bytes; "
        f"rerun the same command to resume from the bytes kept in {part}."
    )
    assert part.stat().st_size == size // 2
    (result,) = _get(srv, dest, limits=DownloadLimits(retries=0))
    assert result.status == "resumed" and not part.exists()


def test_a_range_answer_from_the_wrong_offset_is_refused(srv: Server, tmp_path: Path) -> None:
    srv.behaviour.drop_first.add(f"/{MUG_REL}")
    srv.behaviour.bad_range.add(f"/{MUG_REL}")
    with pytest.raises(DownloadError, match=r"answered a range request from byte \d+ with "):
        _get(srv, tmp_path / "ycb")


# ------------------------------------------------------------------ what the archive holds
def test_an_archive_without_the_meshes_is_not_installed(srv: Server, tmp_path: Path) -> None:
    srv.put(MUG_REL, tgz({f"{MUG}/google_16k/README.txt": b"no mesh here"}))
    with pytest.raises(DownloadError) as info:
        _get(srv, tmp_path / "ycb")
    assert str(info.value) == (
        "archive 025_mug_google_16k.tgz.part holds none of the expected meshes "
        "(025_mug/google_16k/textured.obj, 025_mug/google_16k/nontextured.ply, "
        "025_mug/google_16k/nontextured.stl); it was not installed"
    )
    assert not (tmp_path / "ycb" / MUG).exists() and _no_parts(tmp_path / "ycb")


# ------------------------------------------------------------------ offline (issue 18)
def test_offline_error_says_what_failed_and_what_to_do_and_leaves_nothing(tmp_path: Path) -> None:
    with socket.socket() as sock:  # a port nobody listens on: connection refused
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    dest = tmp_path / "new" / "ycb"
    with pytest.raises(DownloadError) as info:
        download_ycb(["006_mustard_bottle"], dest, base_url=f"http://127.0.0.1:{port}")
    message = str(info.value)
    url = f"http://127.0.0.1:{port}/google/006_mustard_bottle_google_16k.tgz"
    assert message.startswith(
        f"cannot download YCB object '006_mustard_bottle': 127.0.0.1:{port} is unreachable "
        f"(GET {url}: [Errno 111] Connection refused). If this machine is offline, copy a YCB data "
        "root in the official layout (<root>/006_mustard_bottle/google_16k/textured.obj"
    )
    assert "`export GRASP_TYPE_BENCH_YCB=<root>`" in message and "SHA256SUMS" not in message
    assert not (tmp_path / "new").exists()  # no empty dest or .downloads/ left behind


def test_the_official_bucket_is_https_and_never_asked_for_a_checksum_file() -> None:
    assert OFFICIAL_BASE_URL == "https://ycb-benchmarks.s3.amazonaws.com/data"
    assert LEGACY_BASE_URL.startswith("http://ycb-benchmarks.s3-website")
    limits = DownloadLimits()
    assert dl._published_checksums(OFFICIAL_BASE_URL, limits) == {}  # no request made


def test_redirects_from_https_to_http_are_refused() -> None:
    handler = _NoDowngrade()
    req = urllib.request.Request("https://example.org/data/a.tgz")
    with pytest.raises(DownloadError, match=r"redirected to http://evil\.example/a\.tgz: refused"):
        handler.redirect_request(req, None, 302, "Found", {}, "http://evil.example/a.tgz")
    follow = handler.redirect_request(req, None, 302, "Found", {}, "https://cdn.example.org/a.tgz")
    assert follow is not None and follow.full_url == "https://cdn.example.org/a.tgz"


# ------------------------------------------------------------------ checksum sources
def test_pinned_checksums_apply_and_the_caller_overrides_them(
    srv: Server, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    good = hashlib.sha256((srv.www / MUG_REL).read_bytes()).hexdigest()
    monkeypatch.setattr(checksums, "pinned_checksums", lambda: {MUG_REL: "f" * 64})
    with pytest.raises(DownloadError, match=rf"expected SHA-256 {'f' * 64}, got {good}"):
        _get(srv, tmp_path / "a")
    (result,) = _get(srv, tmp_path / "b", checksums={MUG_REL: good})
    assert result.verified and result.sha256 == good
    assert all(path != "/SHA256SUMS" for path, _ in srv.log)  # known hashes: no checksum file


def test_the_shipped_pin_file_holds_only_measured_hex_digests() -> None:
    data = json.loads(paths.asset_path("datasets", "ycb_checksums.json").read_text("utf-8"))
    assert data["schema"] == 1 and isinstance(data["sha256"], dict)
    for rel, digest in data["sha256"].items():
        assert rel.startswith(("google/", "berkeley/")) and len(digest) == 64
    assert dl.pinned_checksums() == data["sha256"]


def test_limits_are_validated() -> None:
    with pytest.raises(ConfigError, match=r"deadline must be a positive number of seconds, got 0"):
        DownloadLimits(deadline=0)
    with pytest.raises(ConfigError, match=r"max_members must be a positive integer, got 1.5"):
        DownloadLimits(max_members=1.5)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"retries must be an integer >= 0, got -1"):
        DownloadLimits(retries=-1)
