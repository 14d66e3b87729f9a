"""Download YCB objects from the official per-object archives into the official layout.

Source of the URL layout: the YCB project's download script (``ycb_downloader.py`` from
ycbbenchmarks.com, as mirrored in sea-bass/ycb-tools ``download_ycb_dataset.py``):
``<base>/google/<id>_google_16k.tgz`` holds ``<id>/google_16k/textured.obj`` etc., and
``<base>/berkeley/<id>/<id>_berkeley_meshes.tgz`` holds ``<id>/tsdf/`` and ``<id>/poisson/`` (the
fallback for objects without a Google scan, such as 001). Base URL: argument, else
``$GRASP_TYPE_BENCH_YCB_URL``, else :data:`OFFICIAL_BASE_URL`: the bucket's HTTPS endpoint (the
script's ``http://ycb-benchmarks.s3-website-us-east-1.amazonaws.com`` website endpoint serves the
same files but has no TLS; given explicitly it is replaced by the HTTPS one).

Checksums: every archive is hashed (SHA-256). The expected value comes, in this order, from the
``checksums`` argument, the checksums pinned in the package (:func:`pinned_checksums`), a
``SHA256SUMS`` file (``sha256sum`` format) at a non-official base URL (requested only once an
archive has arrived and only when neither of the first two knows it), or the hash recorded when
the archive was first downloaded into this data root (``<dest>/.downloads/manifest.json``, trust
on first use); a mismatch deletes the file and raises. The official bucket publishes no checksum
file, so none is requested from it.

Limits (:class:`DownloadLimits`): a total deadline per archive besides the per-read timeout, the
archive size, the size of a checksum file, the number and total size of the unpacked members. A
dropped connection (a body shorter than its ``Content-Length``) is resumed with a range request,
also on the next run from the kept ``.part`` file. Unpacking is :mod:`.unpack`'s (PEP 706 ``data``
filter) and requires the archive to hold its meshes. Reruns skip objects already unpacked; an
offline machine gets one error saying what failed and how to install a copied data root. Nothing
prompts, and a failed run leaves no empty folders behind.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

from grasp_type_bench._atomic import write_text_atomic
from grasp_type_bench.objects.cache import file_sha256
from grasp_type_bench.objects.catalog import OBJECT_SETS, catalog, suggest
from grasp_type_bench.objects.checksums import ExpectedChecksums, parse_checksums, pinned_checksums
from grasp_type_bench.objects.datasets import YCB_MESH_CANDIDATES
from grasp_type_bench.objects.download_limits import DownloadLimits
from grasp_type_bench.objects.errors import DownloadError, UnknownObjectError
from grasp_type_bench.objects.http_get import (
    NotFound,
    Unreachable,
    fetch_bytes,
    fetch_to_file,
)
from grasp_type_bench.objects.unpack import unpack_archive

__all__ = [
    "ENV_YCB_URL",
    "LEGACY_BASE_URL",
    "OFFICIAL_BASE_URL",
    "DownloadLimits",
    "DownloadResult",
    "default_ycb_objects",
    "download_ycb",
    "parse_checksums",
    "pinned_checksums",
]

#: The YCB bucket over HTTPS (its S3 REST endpoint).
OFFICIAL_BASE_URL = "https://ycb-benchmarks.s3.amazonaws.com/data"
#: The URL of the YCB download script: the same bucket's website endpoint, plain HTTP only.
LEGACY_BASE_URL = "http://ycb-benchmarks.s3-website-us-east-1.amazonaws.com/data"
#: Environment variable overriding the archive base URL (mirrors, tests).
ENV_YCB_URL = "GRASP_TYPE_BENCH_YCB_URL"

#: Archive path under the base URL and the mesh that proves it is unpacked, per kind.
_KINDS: dict[str, tuple[str, str]] = {
    "google_16k": ("google/{id}_google_16k.tgz", "google_16k/textured.obj"),
    "berkeley": ("berkeley/{id}/{id}_berkeley_meshes.tgz", "poisson/textured.obj"),
}
#: Folders of ``<id>/`` each kind's archive fills (one of their meshes must be in it).
_KIND_FOLDERS = {"google_16k": ("google_16k",), "berkeley": ("tsdf", "poisson")}
_YCB_ID = re.compile(r"^\d{3}(-[a-z])?_[a-z0-9_]+$")
_DOWNLOADS = ".downloads"


@dataclass(frozen=True)
class DownloadResult:
    """What happened to one object.

    Attributes:
        object_id: The YCB id.
        status: ``"present"`` (already unpacked), ``"downloaded"`` or ``"resumed"``.
        kind: Archive kind (``google_16k`` or ``berkeley``).
        sha256: SHA-256 of the archive (None when it was already present and unrecorded).
        verified: Whether the hash was checked against an expected value (given, pinned,
            published, or recorded when this archive was first downloaded).
        path: The object's folder in the data root.
    """

    object_id: str
    status: str
    kind: str
    sha256: str | None
    verified: bool
    path: Path


def default_ycb_objects() -> tuple[str, ...]:
    """Every YCB object of the catalog (the paper's YCB test objects and ``ycb-train``)."""
    return tuple(i for i, e in catalog().items() if e.source == "ycb")


def _check_ids(objects: Iterable[str]) -> list[str]:
    ids = list(objects)
    known = [*default_ycb_objects(), "001_chips_can"]
    for object_id in ids:
        if not _YCB_ID.match(object_id):
            raise UnknownObjectError(
                f"{object_id!r} is not a YCB object id (<3 digits>[-letter]_<name>, e.g. "
                f"006_mustard_bottle).{suggest(object_id, known)} YCB ids of the catalog: the sets "
                f"paper and ycb-train ({len(OBJECT_SETS['ycb-train'])} objects)."
            )
    return ids


def _published_checksums(base: str, limits: DownloadLimits) -> dict[str, str]:
    if base in (OFFICIAL_BASE_URL, LEGACY_BASE_URL):
        return {}  # the official bucket publishes none: do not ask it
    url = f"{base}/SHA256SUMS"
    try:
        data = fetch_bytes(url, limits.budget(limits.max_checksum_bytes), limits.deadline)
    except NotFound:
        return {}
    try:
        return parse_checksums(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise DownloadError(f"{url} is not a text checksum file") from None


def _manifest(dest: Path) -> dict[str, dict[str, str]]:
    path = dest / _DOWNLOADS / "manifest.json"
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except ValueError as exc:
        raise DownloadError(
            f"{path} is damaged ({exc}); delete it (it only records the hashes of earlier "
            "downloads) and rerun"
        ) from None
    return data if isinstance(data, dict) else {}


def _save_manifest(dest: Path, data: Mapping[str, Mapping[str, str]]) -> None:
    path = dest / _DOWNLOADS / "manifest.json"
    write_text_atomic(path, json.dumps(data, indent=1, sort_keys=True))


def _meshes(kind: str) -> tuple[str, ...]:
    folders = _KIND_FOLDERS[kind]
    return tuple(m for m in YCB_MESH_CANDIDATES if m.split("/")[0] in folders)


def _one(
    object_id: str,
    kind: str,
    base: str,
    dest: Path,
    expected_for: ExpectedChecksums,
    limits: DownloadLimits,
) -> DownloadResult:
    rel = _KINDS[kind][0].format(id=object_id)
    url = f"{base}/{rel}"
    part = dest / _DOWNLOADS / (Path(rel).name + ".part")
    budget = limits.budget(limits.max_archive_bytes, limits.retries)
    resumed = fetch_to_file(url, part, budget, limits.deadline)
    digest = file_sha256(part)
    expected = expected_for(object_id, kind, rel)
    if expected is not None and digest != expected:
        part.unlink()
        raise DownloadError(
            f"checksum mismatch for {url}: expected SHA-256 {expected}, got {digest}; the "
            "file was deleted. Rerun to fetch it again; if it persists the mirror is bad."
        )
    try:
        unpack_archive(
            part,
            object_id,
            dest,
            _meshes(kind),
            max_members=limits.max_members,
            max_unpacked_bytes=limits.max_unpacked_bytes,
        )
    finally:  # a bad archive must not be "resumed" forever: the next run fetches it anew
        part.unlink()
    status = "resumed" if resumed else "downloaded"
    return DownloadResult(object_id, status, kind, digest, expected is not None, dest / object_id)


def _offline(object_id: str, exc: Unreachable) -> DownloadError:
    host = urlsplit(exc.url).netloc or exc.url
    return DownloadError(
        f"cannot download YCB object {object_id!r}: {host} is unreachable (GET {exc.url}: "
        f"{exc.reason}). If this machine is offline, copy a YCB data root in the official layout "
        f"(<root>/{object_id}/google_16k/textured.obj, as the YCB download script writes it) "
        f"from a machine that has one and `export GRASP_TYPE_BENCH_YCB=<root>`; otherwise rerun "
        f"when {host} can be reached."
    )


def _tidy(root: Path, created: list[Path]) -> None:
    """Remove the folders this run created if they are empty (a failed first run)."""
    for folder in (root / _DOWNLOADS, *reversed(created)):
        with contextlib.suppress(OSError):  # not empty, or already gone
            folder.rmdir()


def _fetch_object(
    object_id: str,
    kinds: tuple[str, ...],
    base: str,
    root: Path,
    expected_for: ExpectedChecksums,
    limits: DownloadLimits,
) -> tuple[DownloadResult, str]:
    for kind in kinds:
        rel = _KINDS[kind][0].format(id=object_id)
        try:
            return _one(object_id, kind, base, root, expected_for, limits), rel
        except NotFound:
            (root / _DOWNLOADS / (Path(rel).name + ".part")).unlink(missing_ok=True)
    tried = ", ".join(f"{base}/{_KINDS[k][0].format(id=object_id)}" for k in kinds)
    raise DownloadError(f"no archive found for {object_id!r}: tried {tried} (HTTP 404).")


def download_ycb(
    objects: Iterable[str] | None = None,
    dest: str | os.PathLike[str] = ".",
    *,
    base_url: str | None = None,
    checksums: Mapping[str, str] | None = None,
    kinds: tuple[str, ...] = ("google_16k", "berkeley"),
    timeout: float | None = None,
    limits: DownloadLimits | None = None,
) -> list[DownloadResult]:
    """Fetch YCB objects into ``dest`` in the official layout (``dest/<id>/google_16k/...``).

    Args:
        objects: YCB ids; None = :func:`default_ycb_objects`.
        dest: Data root to fill (then ``export GRASP_TYPE_BENCH_YCB=dest``).
        base_url: Archive base URL; None = ``$GRASP_TYPE_BENCH_YCB_URL`` or the official bucket.
        checksums: Expected SHA-256 per archive path under the base
            (``google/<id>_google_16k.tgz``), over the pinned ones; None reads
            ``<base>/SHA256SUMS`` when a non-official server has one.
        kinds: Archive kinds to try in order; the first the server has is used.
        timeout: Socket timeout per connect and read [s]; overrides ``limits.timeout``.
        limits: Deadline and size limits (:class:`DownloadLimits`).

    Raises:
        UnknownObjectError: an id is malformed. DownloadError: unreachable host, HTTP failure,
        checksum mismatch, a limit exceeded, an unsafe or mesh-less archive, or no archive of
        any kind exists for an object.
    """
    ids = _check_ids(default_ycb_objects() if objects is None else objects)
    for kind in kinds:
        if kind not in _KINDS:
            raise DownloadError(f"unknown archive kind {kind!r}; known: {', '.join(_KINDS)}")
    limits = limits or DownloadLimits()
    if timeout is not None:
        limits = dataclasses.replace(limits, timeout=timeout)
    base = (base_url or os.environ.get(ENV_YCB_URL) or OFFICIAL_BASE_URL).rstrip("/")
    if base == LEGACY_BASE_URL:
        base = OFFICIAL_BASE_URL  # the same files over TLS
    root = Path(dest).expanduser()
    created = [p for p in (*reversed(root.parents), root) if not p.exists()]
    record = _manifest(root)
    expected_for = ExpectedChecksums(checksums, lambda: _published_checksums(base, limits), record)
    results = []
    try:
        for object_id in ids:
            present = next((k for k in kinds if (root / object_id / _KINDS[k][1]).is_file()), None)
            if present is not None:
                sha = record.get(object_id, {}).get("sha256")
                results.append(
                    DownloadResult(object_id, "present", present, sha, False, root / object_id)
                )
                continue
            try:
                (root / _DOWNLOADS).mkdir(parents=True, exist_ok=True)
                result, rel = _fetch_object(object_id, kinds, base, root, expected_for, limits)
            except Unreachable as exc:
                raise _offline(object_id, exc) from None
            record[object_id] = {
                "kind": result.kind,
                "sha256": str(result.sha256),
                "url": f"{base}/{rel}",
            }
            _save_manifest(root, record)
            results.append(result)
    finally:
        _tidy(root, created)
    return results
