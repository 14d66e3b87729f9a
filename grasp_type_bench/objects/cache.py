"""The on-disk cache of processed objects: one ``.npz`` file per entry, written atomically.

An entry holds numeric arrays and a JSON manifest (schema version, the full key payload and a
SHA-256 of the arrays). Writes go to a temporary file in the same folder, are flushed to disk and
then moved into place with ``os.replace``, so a reader sees either no entry or a whole one. A
process about to build a missing entry first takes an exclusive lock on a ``.lock`` file next to
it (:func:`entry_lock`, POSIX ``flock``) and looks again, so parallel workers wait for the one
that builds the entry instead of each repeating the work; the operating system drops the lock of
a process that dies. (Without ``fcntl``, e.g. on Windows, there is no lock: both processes build
it and the last rename wins; both wrote the same content.) A truncated or edited entry fails
its checksum and reads as a miss, so it is rebuilt. No pickle: ``np.load(allow_pickle=False)``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
import warnings
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CACHE_SCHEMA",
    "arrays_sha256",
    "cache_key",
    "entry_lock",
    "file_sha256",
    "read_entry",
    "write_entry",
]

#: Bump when the content or meaning of an entry changes; old entries then miss.
CACHE_SCHEMA = 1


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


@contextlib.contextmanager
def entry_lock(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``path`` + ``.lock`` (blocking) while building that entry."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock (see the module docstring)
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "a+b") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def write_entry(path: Path, arrays: Mapping[str, np.ndarray], manifest: Mapping[str, Any]) -> None:
    """Atomically write one cache entry.

    Args:
        path: Final ``.npz`` path; its folder is created.
        arrays: Numeric arrays (no object dtype).
        manifest: JSON-serialisable description; ``schema`` and ``arrays_sha256`` are added.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    full = {**manifest, "schema": CACHE_SCHEMA, "arrays_sha256": arrays_sha256(arrays)}
    payload = {**arrays, "manifest": np.array(json.dumps(full, sort_keys=True))}
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **payload)  # type: ignore[arg-type]
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_entry(path: Path, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
    """Read a cache entry; None when it is missing, stale or corrupt (a warning says which).

    Args:
        path: The entry's ``.npz`` path.
        key: The cache key the entry must carry in its manifest.
    """
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files if name != "manifest"}
            manifest = json.loads(str(data["manifest"]))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        warnings.warn(f"corrupt cache entry {path} ({exc}); rebuilding it", stacklevel=3)
        return None
    if manifest.get("schema") != CACHE_SCHEMA or manifest.get("key") != key:
        return None
    if manifest.get("arrays_sha256") != arrays_sha256(arrays):
        warnings.warn(f"cache entry {path} fails its checksum; rebuilding it", stacklevel=3)
        return None
    return arrays, manifest
