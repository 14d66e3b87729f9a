"""Download YCB objects from the official per-object archives into the official layout.

Source of the URL layout: the YCB project's download script (``ycb_downloader.py`` from
ycbbenchmarks.com, as mirrored in sea-bass/ycb-tools ``download_ycb_dataset.py``):
``<base>/google/<id>_google_16k.tgz`` holds ``<id>/google_16k/textured.obj`` etc., and
``<base>/berkeley/<id>/<id>_berkeley_meshes.tgz`` holds ``<id>/tsdf/`` and ``<id>/poisson/`` (the
fallback for objects without a Google scan, such as 001). Base URL: argument, else
``$GRASP_TYPE_BENCH_YCB_URL``, else :data:`OFFICIAL_BASE_URL`.

Checksums: every archive is hashed (SHA-256) while it streams. Expected values come from the
``checksums`` argument, else a ``SHA256SUMS`` file (``sha256sum`` format) at the base URL; a
mismatch deletes the file and raises. The official bucket publishes no checksum file, so there the
hash of the first download is recorded in ``<dest>/.downloads/manifest.json`` (trust on first use)
and reported. Reruns skip objects already unpacked (idempotent); an interrupted download resumes
from its ``.part`` file with an HTTP range request. Nothing prompts.
"""

from __future__ import annotations

import http.client
import json
import os
import re
import shutil
import tarfile
import tempfile
import urllib.error
import urllib.request
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from grasp_type_bench._atomic import write_text_atomic
from grasp_type_bench.objects.cache import file_sha256
from grasp_type_bench.objects.catalog import OBJECT_SETS, catalog, suggest
from grasp_type_bench.objects.errors import DownloadError, UnknownObjectError

__all__ = [
    "ENV_YCB_URL",
    "OFFICIAL_BASE_URL",
    "DownloadResult",
    "default_ycb_objects",
    "download_ycb",
]

OFFICIAL_BASE_URL = "http://ycb-benchmarks.s3-website-us-east-1.amazonaws.com/data"
#: Environment variable overriding the archive base URL (mirrors, tests).
ENV_YCB_URL = "GRASP_TYPE_BENCH_YCB_URL"

#: Archive path under the base URL and the mesh that proves it is unpacked, per kind.
_KINDS: dict[str, tuple[str, str]] = {
    "google_16k": ("google/{id}_google_16k.tgz", "google_16k/textured.obj"),
    "berkeley": ("berkeley/{id}/{id}_berkeley_meshes.tgz", "poisson/textured.obj"),
}
_YCB_ID = re.compile(r"^\d{3}(-[a-z])?_[a-z0-9_]+$")
_CHUNK = 1 << 16


@dataclass(frozen=True)
class DownloadResult:
    """What happened to one object.

    Attributes:
        object_id: The YCB id.
        status: ``"present"`` (already unpacked), ``"downloaded"`` or ``"resumed"``.
        kind: Archive kind (``google_16k`` or ``berkeley``).
        sha256: SHA-256 of the archive (None when it was already present and unrecorded).
        verified: Whether the hash was checked against an expected value (a published checksum,
            or the hash recorded when this archive was first downloaded).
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


def _fetch_text(url: str, timeout: float) -> str | None:
    try:
        with urllib.request.urlopen(url, timeout=timeout) as resp:
            return str(resp.read().decode())
    except urllib.error.HTTPError as exc:
        if exc.code == 404:
            return None
        raise DownloadError(f"GET {url} failed: HTTP {exc.code} {exc.reason}") from exc
    except urllib.error.URLError as exc:
        raise DownloadError(f"GET {url} failed: {exc.reason}") from exc


def _published_checksums(base: str, timeout: float) -> dict[str, str]:
    text = _fetch_text(f"{base}/SHA256SUMS", timeout)
    sums: dict[str, str] = {}
    for line in (text or "").splitlines():
        parts = line.split()
        if len(parts) == 2 and re.fullmatch(r"[0-9a-f]{64}", parts[0]):
            sums[parts[1].lstrip("*").removeprefix("./")] = parts[0]
    return sums


def _stream(url: str, part: Path, timeout: float) -> bool:
    """Download ``url`` into ``part``, resuming it if it exists; True if it resumed."""
    offset = part.stat().st_size if part.exists() else 0
    request = urllib.request.Request(url, headers={"Range": f"bytes={offset}-"} if offset else {})
    try:
        resp = urllib.request.urlopen(request, timeout=timeout)
    except urllib.error.HTTPError as exc:
        if exc.code == 416 and offset:  # the part file is already complete
            return True
        raise DownloadError(f"GET {url} failed: HTTP {exc.code} {exc.reason}") from exc
    except urllib.error.URLError as exc:
        raise DownloadError(f"GET {url} failed: {exc.reason}") from exc
    with resp:
        resumed = offset > 0 and resp.status == 206
        try:
            with open(part, "ab" if resumed else "wb") as fh:
                shutil.copyfileobj(resp, fh, _CHUNK)
        except (OSError, http.client.HTTPException) as exc:
            raise DownloadError(
                f"download of {url} was interrupted ({exc!r}); rerun the same command to resume "
                f"from the {part.stat().st_size if part.exists() else 0} bytes kept in {part}."
            ) from exc
    return resumed


def _unpack(archive: Path, object_id: str, dest: Path) -> None:
    """Extract into a temporary folder, check the layout, then move each subfolder into place."""
    with tempfile.TemporaryDirectory(dir=dest, prefix=".unpack-") as tmp:
        try:
            with tarfile.open(archive, "r:gz") as tar:
                for member in tar.getmembers():
                    name = Path(member.name)
                    if (
                        name.is_absolute()
                        or ".." in name.parts
                        or not (member.isfile() or member.isdir())
                    ):
                        raise DownloadError(
                            f"archive {archive.name} has an unsafe member {member.name!r}"
                        )
                tar.extractall(tmp)  # members checked above
        except (tarfile.TarError, OSError, EOFError) as exc:
            raise DownloadError(f"archive {archive.name} is not a readable .tgz: {exc}") from exc
        src = Path(tmp) / object_id
        if not src.is_dir():
            raise DownloadError(f"archive {archive.name} has no top-level folder {object_id}/")
        target = dest / object_id
        target.mkdir(parents=True, exist_ok=True)
        for sub in src.iterdir():
            final = target / sub.name
            if final.is_dir():
                shutil.rmtree(final)
            os.replace(sub, final)


def _manifest(dest: Path) -> dict[str, dict[str, str]]:
    path = dest / ".downloads" / "manifest.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def _save_manifest(dest: Path, data: Mapping[str, Mapping[str, str]]) -> None:
    path = dest / ".downloads" / "manifest.json"
    write_text_atomic(path, json.dumps(data, indent=1, sort_keys=True))


def _one(
    object_id: str, kind: str, base: str, dest: Path, expected: str | None, timeout: float
) -> DownloadResult:
    rel = _KINDS[kind][0].format(id=object_id)
    part = dest / ".downloads" / (Path(rel).name + ".part")
    resumed = _stream(f"{base}/{rel}", part, timeout)
    digest = file_sha256(part)
    if expected is not None and digest != expected:
        part.unlink()
        raise DownloadError(
            f"checksum mismatch for {base}/{rel}: expected SHA-256 {expected}, got {digest}; the "
            "file was deleted. Rerun to fetch it again; if it persists the mirror is bad."
        )
    try:
        _unpack(part, object_id, dest)
    finally:  # a bad archive must not be "resumed" forever: the next run fetches it anew
        part.unlink()
    status = "resumed" if resumed else "downloaded"
    return DownloadResult(object_id, status, kind, digest, expected is not None, dest / object_id)


def download_ycb(
    objects: Iterable[str] | None = None,
    dest: str | os.PathLike[str] = ".",
    *,
    base_url: str | None = None,
    checksums: Mapping[str, str] | None = None,
    kinds: tuple[str, ...] = ("google_16k", "berkeley"),
    timeout: float = 60.0,
) -> list[DownloadResult]:
    """Fetch YCB objects into ``dest`` in the official layout (``dest/<id>/google_16k/...``).

    Args:
        objects: YCB ids; None = :func:`default_ycb_objects`.
        dest: Data root to fill (then ``export GRASP_TYPE_BENCH_YCB=dest``).
        base_url: Archive base URL; None = ``$GRASP_TYPE_BENCH_YCB_URL`` or the official bucket.
        checksums: Expected SHA-256 per archive path under the base
            (``google/<id>_google_16k.tgz``);
            None reads ``<base>/SHA256SUMS`` when the server has one.
        kinds: Archive kinds to try in order; the first the server has is used.
        timeout: Socket timeout per request [s].

    Raises:
        UnknownObjectError: an id is malformed. DownloadError: HTTP failure, checksum mismatch,
        bad archive, or no archive of any kind exists for an object.
    """
    ids = _check_ids(default_ycb_objects() if objects is None else objects)
    for kind in kinds:
        if kind not in _KINDS:
            raise DownloadError(f"unknown archive kind {kind!r}; known: {', '.join(_KINDS)}")
    base = (base_url or os.environ.get(ENV_YCB_URL) or OFFICIAL_BASE_URL).rstrip("/")
    root = Path(dest).expanduser()
    (root / ".downloads").mkdir(parents=True, exist_ok=True)
    record = _manifest(root)
    sums: Mapping[str, str] | None = checksums
    results = []
    for object_id in ids:
        present = next((k for k in kinds if (root / object_id / _KINDS[k][1]).is_file()), None)
        if present is not None:
            sha = record.get(object_id, {}).get("sha256")
            results.append(
                DownloadResult(object_id, "present", present, sha, False, root / object_id)
            )
            continue
        if sums is None:
            sums = _published_checksums(base, timeout)
        result = None
        for kind in kinds:
            rel = _KINDS[kind][0].format(id=object_id)
            # A published checksum wins; else the hash recorded by an earlier download of it.
            earlier = record.get(object_id, {})
            expected = sums.get(rel) or (
                earlier.get("sha256") if earlier.get("kind") == kind else None
            )
            try:
                result = _one(object_id, kind, base, root, expected, timeout)
                break
            except DownloadError as exc:
                if "HTTP 404" not in str(exc):
                    raise
                (root / ".downloads" / (Path(rel).name + ".part")).unlink(missing_ok=True)
        if result is None:
            tried = ", ".join(f"{base}/{_KINDS[k][0].format(id=object_id)}" for k in kinds)
            raise DownloadError(f"no archive found for {object_id!r}: tried {tried} (HTTP 404).")
        record[object_id] = {
            "kind": result.kind,
            "sha256": str(result.sha256),
            "url": f"{base}/{rel}",
        }
        _save_manifest(root, record)
        results.append(result)
    return results
