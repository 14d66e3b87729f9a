"""Where the downloader's expected SHA-256 of an archive comes from.

In this order: the caller's checksums, the checksums pinned in the package
(``assets/datasets/ycb_checksums.json``), the server's ``SHA256SUMS`` file, and the hash recorded
when this data root first downloaded the archive (trust on first use).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Mapping

from grasp_type_bench import paths

__all__ = ["ExpectedChecksums", "parse_checksums", "pinned_checksums"]

_SHA256 = re.compile(r"[0-9a-f]{64}")


def pinned_checksums() -> dict[str, str]:
    """SHA-256 of official archives pinned in the package, by path under the base URL.

    ``assets/datasets/ycb_checksums.json`` holds only values measured on archives fetched from
    the official bucket (``tools/pin_ycb_checksums.py`` writes it); it ships empty until someone
    has done so online.
    """
    data = json.loads(paths.asset_path("datasets", "ycb_checksums.json").read_text("utf-8"))
    sums = data.get("sha256", {})
    return {str(k): str(v) for k, v in sums.items() if _SHA256.fullmatch(str(v))}


def parse_checksums(text: str) -> dict[str, str]:
    """``{path: sha256}`` from ``sha256sum`` output (``<hex>  <path>`` lines; others ignored)."""
    sums: dict[str, str] = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 2 and _SHA256.fullmatch(parts[0].lower()):
            sums[parts[1].lstrip("*").removeprefix("./")] = parts[0].lower()
    return sums


class ExpectedChecksums:
    """The expected SHA-256 of an archive: given > pinned > published > recorded earlier.

    A non-official server's ``SHA256SUMS`` is requested only once an archive has arrived and
    neither the caller nor the package pinned its hash, so an unreachable host is reported as
    the archive's GET, never as a checksum file's the user did not ask for.
    """

    def __init__(
        self,
        given: Mapping[str, str] | None,
        published: Callable[[], dict[str, str]],
        record: Mapping[str, Mapping[str, str]],
    ) -> None:
        """
        Args:
            given: The caller's checksums (win over everything).
            published: Fetches the server's checksum file (called at most once, when needed).
            record: The data root's download manifest (object id -> kind, sha256).
        """
        self._known = {**pinned_checksums(), **(given or {})}
        self._fetch, self._record = published, record
        self._published: dict[str, str] | None = None

    def __call__(self, object_id: str, kind: str, rel: str) -> str | None:
        """The expected SHA-256 of archive ``rel`` (object ``object_id``, ``kind``), or None."""
        if rel in self._known:
            return self._known[rel]
        if self._published is None:
            self._published = self._fetch()
        if rel in self._published:
            return self._published[rel]
        earlier = self._record.get(object_id, {})
        return earlier.get("sha256") if earlier.get("kind") == kind else None
