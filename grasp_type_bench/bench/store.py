"""Crash-safe result store: one JSONL file per results directory.

Layout of ``<dir>/results.jsonl``: the first line is a header (``"record_type": "header"``) with
the protocol, its hash and the resolved object ids; every further line is one
:class:`~grasp_type_bench.bench.records.TrialRecord`. The header is written atomically (temporary
file, fsync, rename); each record is appended with one ``write`` followed by ``flush`` and
``os.fsync``, so a crash loses at most the record being written. That record can leave a torn
last line (no trailing newline): readers ignore it and a writer truncates it away before
appending, so it is never duplicated nor merged with the next record. Damage anywhere else raises
:class:`StoreCorruptError`. A directory holding another protocol's results is refused, and so is
a record whose ``planner_version`` differs from that planner's stored records (results of a
changed planner are not merged under the same name either).
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from grasp_type_bench._atomic import write_bytes_atomic
from grasp_type_bench.bench.errors import (
    ProtocolMismatchError,
    RecordSchemaError,
    ResultsNotFoundError,
    StoreCorruptError,
    StoreLockedError,
)
from grasp_type_bench.bench.protocol import BenchmarkProtocol, canonical_json
from grasp_type_bench.bench.records import TrialKey, TrialRecord

try:  # POSIX advisory lock; other platforms run unlocked
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["RESULTS_FILE", "ResultSet", "ResultStore", "StoreHeader", "read_results"]

log = logging.getLogger(__name__)

RESULTS_FILE = "results.jsonl"
_LOCK_FILE = ".results.lock"
_HEADER_TYPE = "header"
_HEADER_VERSION = 1


@dataclass(frozen=True)
class StoreHeader:
    """First line of a results file.

    Attributes:
        protocol: The protocol every record of the file belongs to.
        object_ids: The protocol's objects, resolved when the directory was created.
    """

    protocol: BenchmarkProtocol
    object_ids: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready header line."""
        return {
            "record_type": _HEADER_TYPE,
            "header_version": _HEADER_VERSION,
            "protocol": self.protocol.to_dict(),
            "protocol_hash": self.protocol.hash(),
            "object_ids": list(self.object_ids),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], path: Path) -> StoreHeader:
        """Parse a header line; anything else raises StoreCorruptError naming ``path``."""
        if not isinstance(data, Mapping) or data.get("record_type") != _HEADER_TYPE:
            raise StoreCorruptError(
                f"{path} is not a grasp-type-bench results file: its first line is not a header"
            )
        if data.get("header_version") != _HEADER_VERSION:
            raise StoreCorruptError(
                f"{path}: header_version {data.get('header_version')!r} is not supported "
                f"(this version reads {_HEADER_VERSION})"
            )
        protocol = BenchmarkProtocol.from_dict(data["protocol"])
        if protocol.hash() != data.get("protocol_hash"):
            raise StoreCorruptError(
                f"{path}: the header's protocol hashes to {protocol.hash()}, "
                f"not to the stored {data.get('protocol_hash')!r}"
            )
        return cls(protocol=protocol, object_ids=tuple(data["object_ids"]))


@dataclass(frozen=True)
class ResultSet:
    """Everything a results file holds, in file order.

    Attributes:
        path: The results file.
        header: Its header.
        records: Its complete trial records.
        torn_tail_bytes: Length of a torn last line that was ignored (0 when none).
    """

    path: Path
    header: StoreHeader
    records: tuple[TrialRecord, ...]
    torn_tail_bytes: int = 0

    @property
    def protocol(self) -> BenchmarkProtocol:
        """The protocol of the results."""
        return self.header.protocol


def _parse(path: Path) -> tuple[StoreHeader, list[TrialRecord], int, int]:
    """Header, records, byte length of the complete part, torn tail length."""
    raw = path.read_bytes()
    cut = raw.rfind(b"\n") + 1
    tail = raw[cut:]
    lines = raw[:cut].split(b"\n")[:-1]
    if not lines:
        raise StoreCorruptError(f"{path} has no complete header line; delete it to start over")
    header: StoreHeader | None = None
    records: list[TrialRecord] = []
    seen: dict[TrialKey, int] = {}
    versions: dict[str, str] = {}
    for number, line in enumerate(lines, start=1):
        try:
            data = json.loads(line)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise StoreCorruptError(f"{path} line {number} is not valid JSON ({exc})") from None
        if header is None:
            header = StoreHeader.from_dict(data, path)
            continue
        try:
            record = TrialRecord.from_dict(data)
        except RecordSchemaError as exc:
            raise StoreCorruptError(f"{path} line {number}: {exc}") from None
        if record.protocol_hash != header.protocol.hash():
            raise StoreCorruptError(
                f"{path} line {number} has protocol hash {record.protocol_hash}, "
                f"the header {header.protocol.hash()}"
            )
        if record.key in seen:
            raise StoreCorruptError(
                f"{path} line {number} repeats trial {record.key} of line {seen[record.key]}"
            )
        if versions.setdefault(record.planner, record.planner_version) != record.planner_version:
            raise StoreCorruptError(
                f"{path} line {number}: planner {record.planner!r} version "
                f"{record.planner_version!r} differs from its earlier records' "
                f"{versions[record.planner]!r}"
            )
        seen[record.key] = number
        records.append(record)
    assert header is not None
    return header, records, cut, len(tail)


def read_results(out_dir: str | os.PathLike[str]) -> ResultSet:
    """Read a results directory (read-only; a torn last line is ignored, not removed)."""
    path = Path(out_dir) / RESULTS_FILE
    if not path.is_file():
        raise ResultsNotFoundError(
            f"no benchmark results in {Path(out_dir)}: looked for {path}. "
            "Run `grasp-type-bench bench --out DIR` first"
        )
    header, records, _, torn = _parse(path)
    return ResultSet(path=path, header=header, records=tuple(records), torn_tail_bytes=torn)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@dataclass
class ResultStore:
    """Append-only writer of one results directory; use :meth:`open` (a context manager)."""

    path: Path
    header: StoreHeader
    recovered_torn_bytes: int = 0
    _records: dict[TrialKey, TrialRecord] = field(default_factory=dict)
    _versions: dict[str, str] = field(default_factory=dict)
    _file: IO[bytes] | None = None
    _lock: IO[bytes] | None = None

    @classmethod
    def open(
        cls,
        out_dir: str | os.PathLike[str],
        protocol: BenchmarkProtocol,
        object_ids: Sequence[str],
    ) -> ResultStore:
        """Open (creating if needed) ``out_dir`` for ``protocol``.

        Raises:
            ProtocolMismatchError: The directory holds results of another protocol or object list.
            StoreLockedError: Another process has the directory open.
            StoreCorruptError: The file is damaged other than by a torn last line.
        """
        directory = Path(out_dir)
        directory.mkdir(parents=True, exist_ok=True)
        lock = _acquire_lock(directory)
        try:
            store = cls._open_locked(directory, StoreHeader(protocol, tuple(object_ids)))
        except BaseException:
            lock.close()
            raise
        store._lock = lock
        return store

    @classmethod
    def _open_locked(cls, directory: Path, wanted: StoreHeader) -> ResultStore:
        path = directory / RESULTS_FILE
        if not path.exists():
            first_line = canonical_json(wanted.to_dict()).encode("utf-8") + b"\n"
            write_bytes_atomic(path, first_line, fsync=True)
            _fsync_dir(directory)
        header, records, cut, torn = _parse(path)
        _check_same(header, wanted, path)
        if torn:
            log.warning("%s: dropped a torn last line of %d bytes (interrupted write)", path, torn)
            os.truncate(path, cut)
        store = cls(path=path, header=header, recovered_torn_bytes=torn)
        store._records = {r.key: r for r in records}
        store._versions = {r.planner: r.planner_version for r in records}
        store._file = open(path, "ab")  # noqa: SIM115 - held until close()
        if torn:
            os.fsync(store._file.fileno())
        return store

    @property
    def done_keys(self) -> frozenset[TrialKey]:
        """Keys of the trials already stored."""
        return frozenset(self._records)

    @property
    def records(self) -> list[TrialRecord]:
        """Stored records in file order."""
        return list(self._records.values())

    def append(self, record: TrialRecord | Mapping[str, Any]) -> TrialRecord:
        """Validate, write and fsync one record; a duplicate key or foreign protocol raises."""
        if self._file is None:
            raise StoreCorruptError(f"{self.path}: the store is closed")
        rec = record if isinstance(record, TrialRecord) else TrialRecord.from_dict(record)
        if rec.protocol_hash != self.header.protocol.hash():
            raise ProtocolMismatchError(
                f"trial {rec.key} has protocol hash {rec.protocol_hash}; {self.path} holds "
                f"protocol {self.header.protocol.name!r} (hash {self.header.protocol.hash()})"
            )
        if rec.key in self._records:
            raise StoreCorruptError(
                f"{self.path} already holds trial {rec.key}; not appending twice"
            )
        stored = self._versions.get(rec.planner, rec.planner_version)
        if stored != rec.planner_version:
            raise ProtocolMismatchError(
                f"{self.path} holds results of planner {rec.planner!r} version {stored!r}; "
                f"refusing a result of version {rec.planner_version!r}. Results of different "
                "planner versions are never merged: use another output directory"
            )
        self._file.write(canonical_json(rec.to_dict()).encode("utf-8") + b"\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self._records[rec.key] = rec
        self._versions[rec.planner] = rec.planner_version
        return rec

    def close(self) -> None:
        """Close the file and release the directory lock."""
        if self._file is not None:
            self._file.close()
            self._file = None
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __iter__(self) -> Iterator[TrialRecord]:
        return iter(self.records)


def _acquire_lock(directory: Path) -> IO[bytes]:
    lock = open(directory / _LOCK_FILE, "ab")  # noqa: SIM115 - held until close()
    if fcntl is not None:
        try:
            fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            raise StoreLockedError(
                f"{directory} is being written by another grasp-type-bench run; "
                "wait for it to finish or use another output directory"
            ) from None
    return lock


def _check_same(found: StoreHeader, wanted: StoreHeader, path: Path) -> None:
    old, new = found.protocol, wanted.protocol
    if old.hash() != new.hash():
        raise ProtocolMismatchError(
            f"{path} holds results of protocol {old.name!r} v{old.version} (hash "
            f"{old.hash()[:12]}); refusing to add results of protocol {new.name!r} v{new.version} "
            f"(hash {new.hash()[:12]}). Results of different protocols are never merged: use "
            "another output directory"
        )
    if found.object_ids != wanted.object_ids:
        raise ProtocolMismatchError(
            f"{path} was created with objects {list(found.object_ids)} but protocol "
            f"{new.name!r} now resolves to {list(wanted.object_ids)}; use another output directory"
        )
