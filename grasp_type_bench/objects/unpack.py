"""Safe unpacking of one downloaded YCB archive into the data root.

Every member is checked while the archive streams, before anything is written: only regular files
and folders under ``<id>/``, no absolute or ``..`` paths, at most ``max_members`` members and
``max_unpacked_bytes`` in all (a small archive that inflates to gigabytes is refused at the first
member over the limit). Extraction then uses Python's ``data`` filter (PEP 706): no setuid,
setgid or sticky bits, no group/other write bits, owner-readable files, default folder modes, and
no ownership taken from the archive even when run as root. The archive must hold the meshes its
kind promises; only then is it moved into place, folder by folder.
"""

from __future__ import annotations

import os
import shutil
import tarfile
import tempfile
import zlib
from collections.abc import Sequence
from pathlib import Path

from grasp_type_bench.objects.errors import DownloadError

__all__ = ["unpack_archive"]


def _checked_members(
    tar: tarfile.TarFile, archive: str, object_id: str, max_members: int, max_bytes: int
) -> list[tarfile.TarInfo]:
    members: list[tarfile.TarInfo] = []
    total = 0
    for member in tar:
        name = Path(member.name)
        if (
            name.is_absolute()
            or ".." in name.parts
            or not (member.isfile() or member.isdir())
            or name.parts[:1] != (object_id,)
        ):
            raise DownloadError(
                f"archive {archive} has an unsafe member {member.name!r} (only files and folders "
                f"under {object_id}/ are accepted); nothing was unpacked"
            )
        members.append(member)
        total += member.size
        if len(members) > max_members:
            raise DownloadError(
                f"archive {archive} has more than {max_members} members; refused (a YCB archive "
                "holds a few dozen)"
            )
        if total > max_bytes:
            raise DownloadError(
                f"archive {archive} unpacks to more than {max_bytes} bytes; refused (a YCB "
                "archive unpacks to tens of megabytes)"
            )
    return members


def unpack_archive(
    archive: Path,
    object_id: str,
    dest: Path,
    meshes: Sequence[str],
    *,
    max_members: int,
    max_unpacked_bytes: int,
) -> None:
    """Check, extract and move ``archive`` (a .tgz) into ``dest/<object_id>/``.

    Args:
        archive: The downloaded file.
        object_id: The YCB id; every member must lie under ``<object_id>/``.
        dest: The data root.
        meshes: Paths under ``<object_id>/`` of which at least one must be in the archive.
        max_members: Most members accepted.
        max_unpacked_bytes: Most bytes the members may hold together.

    Raises:
        DownloadError: unreadable, unsafe, over a limit, or without any of ``meshes``.
    """
    label = archive.name
    if not hasattr(tarfile, "data_filter"):  # Python < 3.10.12 / 3.11.4: no PEP 706 filters
        raise DownloadError(
            "unpacking archives safely needs Python's tar extraction filters (Python 3.10.12, "
            "3.11.4 or newer); upgrade Python"
        )
    with tempfile.TemporaryDirectory(dir=dest, prefix=".unpack-") as tmp:
        try:
            with tarfile.open(archive, "r:gz") as tar:
                members = _checked_members(tar, label, object_id, max_members, max_unpacked_bytes)
                tar.extractall(tmp, members=members, filter="data")
        except (tarfile.TarError, OSError, EOFError, zlib.error) as exc:
            raise DownloadError(f"archive {label} is not a readable .tgz: {exc}") from exc
        src = Path(tmp) / object_id
        if not any((src / mesh).is_file() for mesh in meshes):
            raise DownloadError(
                f"archive {label} holds none of the expected meshes "
                f"({', '.join(f'{object_id}/{m}' for m in meshes)}); it was not installed"
            )
        target = dest / object_id
        target.mkdir(parents=True, exist_ok=True)
        for sub in src.iterdir():
            final = target / sub.name
            if final.is_dir() and not final.is_symlink():
                shutil.rmtree(final)
            os.replace(sub, final)
