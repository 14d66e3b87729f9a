"""Atomic file writes through a unique temporary file in the destination's folder.

Every writer that must never leave a half-written file writes ``.<name>.<random>.tmp`` beside the
destination and renames it over the destination. The temporary name is unique
(:func:`tempfile.mkstemp`), so two processes (two ``report`` commands on one directory, a
``bench`` finishing beside a ``report``) never rename or truncate each other's file; the last
rename wins and every reader sees one whole version. Readers that scan a folder skip names for
which :func:`is_temp_file` holds.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, BinaryIO

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no advisory locks, single writer assumed
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "TMP_SUFFIX",
    "atomic_file",
    "is_temp_file",
    "lock_directory",
    "write_bytes_atomic",
    "write_text_atomic",
]

#: Suffix of every temporary file written here (names start with a dot as well).
TMP_SUFFIX = ".tmp"


def _current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


# mkstemp creates files 0600; the final files get the mode a plain open() would have given them.
_FILE_MODE = 0o666 & ~_current_umask()


@contextmanager
def atomic_file(path: str | os.PathLike[str], *, fsync: bool = False) -> Iterator[BinaryIO]:
    """A binary file handle whose content replaces ``path`` when the block ends without error.

    Args:
        path: Destination; its folder is created.
        fsync: Flush the data to disk before the rename (for crash-safe stores).

    On any exception the temporary file is removed and ``path`` is untouched.
    """
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=TMP_SUFFIX, dir=dest.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            if fsync:
                os.fsync(fh.fileno())
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, dest)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes, *, fsync: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_file(path, fsync=fsync) as fh:
        fh.write(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike[str], text: str, *, fsync: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns ``path``."""
    return write_bytes_atomic(path, text.encode("utf-8"), fsync=fsync)


def is_temp_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names a temporary file of :func:`atomic_file` (or of older versions,
    which wrote ``<name>.tmp.npz``)."""
    name = Path(path).name
    return (name.startswith(".") and name.endswith(TMP_SUFFIX)) or name.endswith(".tmp.npz")


def lock_directory(directory: Path, lock_name: str, error: Exception) -> IO[bytes]:
    """Hold an exclusive advisory lock on ``directory / lock_name`` until the returned file is
    closed; raise ``error`` at once when another process holds it (two writers appending to
    one results or collection directory would store every trial twice)."""
    lock = open(directory / lock_name, "ab")  # noqa: SIM115 - held until the caller closes it
    if fcntl is not None:
        try:
            fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            raise error from None
    return lock
