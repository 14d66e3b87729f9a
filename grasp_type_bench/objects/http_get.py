"""Bounded HTTP GETs for the downloader: a total deadline, a size limit, resume and short reads.

``urllib``'s own timeout bounds each socket operation only, so a server trickling one byte per
second never times out; here every response is read with ``read1`` (one socket read at a time)
and the clock is checked after each block, so a transfer ends at most one per-read timeout after
its deadline. A body shorter than its ``Content-Length`` (a dropped connection) is detected and
resumed with a range request, its offset checked against ``Content-Range``. Redirects from HTTPS
to plain HTTP are refused.
"""

from __future__ import annotations

import http.client
import io
import re
import time
import urllib.error
import urllib.request
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from grasp_type_bench.objects.errors import DownloadError

__all__ = ["Budget", "DeadlineExceeded", "NotFound", "Unreachable", "fetch_bytes", "fetch_to_file"]

_CHUNK = 1 << 16
_CONTENT_RANGE = re.compile(r"bytes (\d+)-(\d+)/(\d+|\*)")


class NotFound(DownloadError):
    """HTTP 404: the server has no such file."""


class DeadlineExceeded(DownloadError):
    """A transfer did not finish within its total deadline."""


class Unreachable(DownloadError):
    """The host could not be reached at all (DNS, refused connection, no route, TLS)."""

    def __init__(self, url: str, reason: object) -> None:
        super().__init__(f"GET {url} failed: {reason}")
        self.url = url
        self.reason = reason


@dataclass(frozen=True)
class Budget:
    """Limits of one transfer.

    Attributes:
        timeout: Socket timeout of each connect and read [s].
        deadline: Monotonic clock time by which the whole transfer must end [s].
        max_bytes: Largest body accepted [bytes].
        retries: Range requests allowed after a dropped connection.
    """

    timeout: float
    deadline: float
    max_bytes: int
    retries: int = 0

    def left(self, url: str, seconds: float) -> float:
        """Seconds to the deadline; raises when it has passed."""
        left = self.deadline - time.monotonic()
        if left <= 0:
            raise DeadlineExceeded(
                f"GET {url} did not finish within its {seconds:g} s deadline (a stalled or very "
                "slow server); rerun to resume, or raise the deadline (--deadline)."
            )
        return left


class _NoDowngrade(urllib.request.HTTPRedirectHandler):
    def redirect_request(
        self, req: Any, fp: Any, code: int, msg: str, headers: Any, newurl: str
    ) -> urllib.request.Request | None:
        if req.full_url.startswith("https:") and not newurl.startswith("https:"):
            raise DownloadError(f"GET {req.full_url} redirected to {newurl}: refused (not HTTPS)")
        return super().redirect_request(req, fp, code, msg, headers, newurl)


_OPENER = urllib.request.build_opener(_NoDowngrade)


def _open(url: str, budget: Budget, seconds: float, headers: dict[str, str]) -> Any:
    timeout = min(budget.timeout, budget.left(url, seconds))
    request = urllib.request.Request(url, headers=headers)
    try:
        return _OPENER.open(request, timeout=timeout)
    except urllib.error.HTTPError as exc:
        if exc.code == 404:
            raise NotFound(f"GET {url} failed: HTTP 404 {exc.reason}") from None
        if exc.code == 416:
            return exc  # the caller reads its Content-Range
        raise DownloadError(f"GET {url} failed: HTTP {exc.code} {exc.reason}") from None
    except urllib.error.URLError as exc:
        raise Unreachable(url, exc.reason) from None
    except (OSError, http.client.HTTPException) as exc:  # a timeout or reset while connecting
        raise Unreachable(url, exc) from None


def _length(resp: Any) -> int | None:
    value = resp.headers.get("Content-Length")
    return int(value) if value is not None and value.isdigit() else None


def _copy(resp: Any, out: IO[bytes], url: str, budget: Budget, seconds: float, have: int) -> int:
    """Copy the body into ``out`` block by block; returns the bytes written."""
    written = 0
    while True:
        budget.left(url, seconds)
        block = resp.read1(_CHUNK)
        if not block:
            return written
        written += len(block)
        if have + written > budget.max_bytes:
            raise DownloadError(
                f"GET {url} sent more than the {budget.max_bytes} bytes allowed; refused "
                "(raise the limit with max_archive_bytes if the file is genuine)"
            )
        out.write(block)


def fetch_bytes(url: str, budget: Budget, seconds: float) -> bytes:
    """The whole body of ``url`` (at most ``budget.max_bytes``)."""
    resp = _open(url, budget, seconds, {})
    with resp:
        size = _length(resp)
        if size is not None and size > budget.max_bytes:
            raise DownloadError(
                f"GET {url} is {size} bytes, more than the {budget.max_bytes} allowed; refused"
            )
        sink = io.BytesIO()
        try:
            _copy(resp, sink, url, budget, seconds, 0)
        except (OSError, http.client.HTTPException) as exc:
            raise DownloadError(f"GET {url} was interrupted ({exc!r})") from None
    return sink.getvalue()


def _start(resp: Any, offset: int, url: str) -> tuple[int, int | None]:
    """(offset the body starts at, total size or None) of a response to a range request."""
    status = getattr(resp, "status", None) or resp.code
    if status != 206:
        return 0, _length(resp)  # 200: the server sends the whole file
    match = _CONTENT_RANGE.fullmatch(resp.headers.get("Content-Range", "").strip())
    if match is None or int(match.group(1)) != offset:
        raise DownloadError(
            f"GET {url}: the server answered a range request from byte {offset} with "
            f"Content-Range {resp.headers.get('Content-Range')!r}; refused"
        )
    total = None if match.group(3) == "*" else int(match.group(3))
    return offset, total


def fetch_to_file(url: str, part: Path, budget: Budget, seconds: float) -> bool:
    """Download ``url`` into ``part``, continuing an existing ``part`` with a range request.

    Returns:
        Whether any part of the file came from an earlier, interrupted transfer.

    Raises:
        NotFound, Unreachable: no such file, no such host.
        DeadlineExceeded: over the deadline (``part`` is kept for the next run).
        DownloadError: over the size limit (``part`` is deleted), a mismatched range, or a
            connection that kept dropping (``part`` is kept for the next run).
    """
    resumed = False
    attempts = 0
    while True:
        offset = part.stat().st_size if part.exists() else 0
        headers = {"Range": f"bytes={offset}-"} if offset else {}
        resp = _open(url, budget, seconds, headers)
        with resp:
            if getattr(resp, "code", None) == 416:  # nothing after ``offset``: complete?
                match = re.fullmatch(r"bytes \*/(\d+)", resp.headers.get("Content-Range", ""))
                if match is not None and int(match.group(1)) == offset:
                    return True
                part.unlink()  # the kept part is longer than the file: start again
                continue
            start, total = _start(resp, offset, url)
            length = _length(resp)
            expected = total if total is not None else (None if length is None else start + length)
            if expected is not None and expected > budget.max_bytes:
                part.unlink(missing_ok=True)
                raise DownloadError(
                    f"GET {url} is {expected} bytes, more than the {budget.max_bytes} allowed "
                    "for one archive; refused (raise max_archive_bytes if it is genuine)"
                )
            resumed = resumed or start > 0
            part.parent.mkdir(parents=True, exist_ok=True)
            try:
                with open(part, "ab" if start else "wb") as fh:
                    got = start + _copy(resp, fh, url, budget, seconds, start)
                dropped: object = None
            except (OSError, http.client.HTTPException) as exc:
                got, dropped = part.stat().st_size, exc
            except DeadlineExceeded:
                raise  # the part is kept: a rerun resumes it
            except DownloadError:
                part.unlink(missing_ok=True)  # over the size limit
                raise
        if dropped is None and (expected is None or got == expected):
            return resumed
        attempts += 1
        if attempts > budget.retries:
            raise DownloadError(
                f"GET {url}: the connection dropped after {got} of "
                f"{expected if expected is not None else '?'} bytes"
                f"{f' ({dropped!r})' if dropped is not None else ''}; rerun the same command to "
                f"resume from the bytes kept in {part}."
            )
