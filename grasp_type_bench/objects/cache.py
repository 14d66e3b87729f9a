"""The on-disk cache of processed objects: one ``.npz`` file per entry, written atomically.

An entry holds numeric arrays and a JSON manifest (schema version, the full key payload and a
SHA-256 of the arrays). Writes go to a temporary file in the same folder, are flushed to disk and
then moved into place with ``os.replace``, so a reader sees either no entry or a whole one. A
process about to build a missing entry first takes an exclusive lock on a ``.lock`` file next to
it (:func:`entry_lock`, POSIX ``flock``) and looks again, so parallel workers wait for the one
that builds the entry instead of each repeating the work; the operating system drops the lock of
a process that dies. (Without ``fcntl``, e.g. on Windows, there is no lock: both processes build
it and the last rename wins; both wrote the same content.) The entry's checksum covers its
arrays and its whole manifest (key payload, provenance), so a truncated entry, or one whose
arrays or provenance were edited, reads as a miss and is rebuilt, as does anything at the
entry's path that is not a regular file (a directory is removed first). No pickle:
``np.load(allow_pickle=False)``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import warnings
import zipfile
import zlib
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from grasp_type_bench._atomic import atomic_file

__all__ = [
    "CACHE_SCHEMA",
    "arrays_sha256",
    "cache_key",
    "entry_lock",
    "entry_sha256",
    "file_sha256",
    "read_entry",
    "write_entry",
]

#: Bump when the content or meaning of an entry changes; old entries then miss.
#: 2: the entry checksum covers the manifest (entries of schema 1 could not prove theirs).
CACHE_SCHEMA = 2


def cache_key(payload: Mapping[str, Any]) -> str:
    """Hex SHA-256 of the canonical JSON of ``payload`` (sorted keys, no whitespace)."""
    text = json.dumps({"schema": CACHE_SCHEMA, **payload}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 of a file's bytes (read in 1 MiB blocks)."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def arrays_sha256(arrays: Mapping[str, np.ndarray]) -> str:
    """Hex SHA-256 over the names, dtypes, shapes and bytes of ``arrays`` (sorted by name)."""
    digest = hashlib.sha256()
    for name in sorted(arrays):
        arr = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}|{arr.dtype.str}|{arr.shape}|".encode())
        digest.update(arr.tobytes())
    return digest.hexdigest()


def entry_sha256(arrays: Mapping[str, np.ndarray], manifest: Mapping[str, Any]) -> str:
    """Hex SHA-256 over :func:`arrays_sha256` and the canonical JSON of ``manifest`` (without
    its own ``entry_sha256`` field): what an entry's checksum covers."""
    body = {k: v for k, v in manifest.items() if k != "entry_sha256"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    digest = hashlib.sha256(arrays_sha256(arrays).encode())
    digest.update(b"|")
    digest.update(text.encode())
    return digest.hexdigest()


def _clear(path: Path) -> None:
    """Make room for a regular file at ``path``: a directory there (not a link) is removed."""
    if path.is_dir() and not path.is_symlink():
        warnings.warn(f"cache entry {path} is a directory; replacing it", stacklevel=3)
        shutil.rmtree(path)


@contextlib.contextmanager
def entry_lock(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``path`` + ``.lock`` (blocking) while building that entry."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock (see the module docstring)
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    lock = path.with_name(path.name + ".lock")
    _clear(lock)
    with open(lock, "a+b") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def write_entry(path: Path, arrays: Mapping[str, np.ndarray], manifest: Mapping[str, Any]) -> None:
    """Atomically write one cache entry (replacing a directory in its way).

    Args:
        path: Final ``.npz`` path; its folder is created.
        arrays: Numeric arrays (no object dtype).
        manifest: JSON-serialisable description; ``schema``, ``arrays_sha256`` and
            ``entry_sha256`` (arrays and manifest) are added.
    """
    full: dict[str, Any] = {
        **manifest,
        "schema": CACHE_SCHEMA,
        "arrays_sha256": arrays_sha256(arrays),
    }
    full["entry_sha256"] = entry_sha256(arrays, full)
    payload = {**arrays, "manifest": np.array(json.dumps(full, sort_keys=True))}
    _clear(path)
    with atomic_file(path, fsync=True) as fh:
        np.savez(fh, **payload)  # type: ignore[arg-type]


def read_entry(path: Path, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
    """Read a cache entry; None when it is missing, stale or corrupt (a warning says which).

    Args:
        path: The entry's ``.npz`` path.
        key: The cache key the entry must carry in its manifest.
    """
    if not os.path.lexists(path):
        return None
    if not path.is_file():  # a directory, a dangling link, a FIFO ...: never read, rebuilt
        warnings.warn(f"cache entry {path} is not a regular file; rebuilding it", stacklevel=3)
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files if name != "manifest"}
            manifest = json.loads(str(data["manifest"]))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        warnings.warn(f"corrupt cache entry {path} ({exc}); rebuilding it", stacklevel=3)
        return None
    if not isinstance(manifest, dict):
        warnings.warn(f"cache entry {path} has no manifest object; rebuilding it", stacklevel=3)
        return None
    if manifest.get("schema") != CACHE_SCHEMA or manifest.get("key") != key:
        return None
    try:
        expected = entry_sha256(arrays, manifest)
    except (TypeError, ValueError):  # a manifest that is not plain JSON any more
        expected = None
    if manifest.get("entry_sha256") != expected or manifest.get("arrays_sha256") != arrays_sha256(
        arrays
    ):
        warnings.warn(f"cache entry {path} fails its checksum; rebuilding it", stacklevel=3)
        return None
    return arrays, manifest
