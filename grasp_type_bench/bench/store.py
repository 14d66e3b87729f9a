"""Crash-safe result store: one JSONL file per results directory.

Layout of ``<dir>/results.jsonl``: the first line is a header (``"record_type": "header"``) with
the protocol, its hash and the resolved object ids; every further line is one
:class:`~grasp_type_bench.bench.records.TrialRecord`. The header is written atomically (temporary
file, fsync, rename); each record is appended with one ``write`` followed by ``flush`` and
``os.fsync``, so a crash loses at most the record being written. That record can leave a torn
last line (no trailing newline): readers ignore it and a writer truncates it away before
appending, so it is never duplicated nor merged with the next record. Damage anywhere else raises
:class:`StoreCorruptError`. A directory holding another protocol's results is refused.

A results file holds one planner identity (:mod:`.identity`) per planner name. Opening it for a
run with planners whose identity differs from their stored trials' (another version, package
version, model file or keyword arguments) raises :class:`PlannerChangedError` naming what changed
and the fix; with ``rerun_changed`` the old trials are moved to ``superseded.jsonl`` instead (the
results file is rewritten atomically) and the run does those rows again.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from grasp_type_bench._atomic import lock_directory, write_bytes_atomic
from grasp_type_bench.bench.errors import (
    PlannerChangedError,
    ProtocolMismatchError,
    RecordSchemaError,
    ResultsNotFoundError,
    StoreCorruptError,
    StoreLockedError,
)
from grasp_type_bench.bench.identity import PlannerIdentity, identity_differences
from grasp_type_bench.bench.protocol import BenchmarkProtocol, canonical_json
from grasp_type_bench.bench.records import RECORD_SCHEMA_VERSION, TrialKey, TrialRecord

__all__ = [
    "RESULTS_FILE",
    "SUPERSEDED_FILE",
    "ResultSet",
    "ResultStore",
    "StoreHeader",
    "read_results",
]

log = logging.getLogger(__name__)

RESULTS_FILE = "results.jsonl"
#: Trials set aside by ``rerun_changed`` (header line, then records; an archive, never read back).
SUPERSEDED_FILE = "superseded.jsonl"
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
            stored = data.get("protocol", {})
            added = sorted(
                f.name for f in dataclasses.fields(BenchmarkProtocol) if f.name not in stored
            )
            why = (
                f"it lacks the protocol fields {added}: an older grasp-type-bench wrote it"
                if added
                else "an older grasp-type-bench (other trial or camera fields) wrote it, or it "
                "was edited"
            )
            raise StoreCorruptError(
                f"{path}: the header's protocol hashes to {protocol.hash()}, not to the stored "
                f"{data.get('protocol_hash')!r}: {why}. Its results belong to that protocol; read "
                "them with the version that wrote them, or run the protocol again into a new "
                "directory"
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
    identities: dict[str, str | None] = {}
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
        digest = record.identity_digest
        if identities.setdefault(record.planner, digest) != digest:
            raise StoreCorruptError(
                f"{path} line {number}: planner {record.planner!r} identity {digest} "
                f"(version {record.planner_version!r}) differs from its earlier records' "
                f"{identities[record.planner]}"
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
    superseded: dict[str, int] = field(default_factory=dict)
    _records: dict[TrialKey, TrialRecord] = field(default_factory=dict)
    _identities: dict[str, str | None] = field(default_factory=dict)
    _file: IO[bytes] | None = None
    _lock: IO[bytes] | None = None

    @classmethod
    def open(
        cls,
        out_dir: str | os.PathLike[str],
        protocol: BenchmarkProtocol,
        object_ids: Sequence[str],
        identities: Mapping[str, PlannerIdentity] | None = None,
        rerun_changed: bool = False,
    ) -> ResultStore:
        """Open (creating if needed) ``out_dir`` for ``protocol``.

        Args:
            out_dir: The results directory.
            protocol: The protocol of the run.
            object_ids: The protocol's resolved objects.
            identities: The identity of every planner this run will write; stored trials of
                those planners under another identity are refused (or set aside).
            rerun_changed: Move such trials to :data:`SUPERSEDED_FILE` (atomically rewriting
                the results file) instead of refusing; the run then does them again.

        Raises:
            ProtocolMismatchError: The directory holds results of another protocol or object list.
            PlannerChangedError: A planner's stored trials have another identity (the message
                says what changed and how to go on).
            StoreLockedError: Another process has the directory open.
            StoreCorruptError: The file is damaged other than by a torn last line.
        """
        directory = Path(out_dir)
        directory.mkdir(parents=True, exist_ok=True)
        lock = _acquire_lock(directory)
        store: ResultStore | None = None
        try:
            store = cls._open_locked(directory, StoreHeader(protocol, tuple(object_ids)))
            changed = store._changed(identities or {})
            if changed and not rerun_changed:
                raise PlannerChangedError(store._changed_message(changed, identities or {}))
            for planner in changed:
                store._supersede(planner)
        except BaseException:
            if store is not None:
                store.close()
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
        store._identities = {r.planner: r.identity_digest for r in records}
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
        if rec.schema_version != RECORD_SCHEMA_VERSION:
            raise StoreCorruptError(
                f"{self.path}: refusing to append a schema-{rec.schema_version} record; "
                f"writers write schema {RECORD_SCHEMA_VERSION}"
            )
        stored = self._identities.get(rec.planner, rec.identity_digest)
        if stored != rec.identity_digest:
            raise PlannerChangedError(
                f"{self.path} holds results of planner {rec.planner!r} identity {stored}; "
                f"refusing a result of identity {rec.identity_digest} (version "
                f"{rec.planner_version!r}). Results of a changed planner are never merged with "
                "the old ones: use another output directory, or rerun_changed"
            )
        self._file.write(canonical_json(rec.to_dict()).encode("utf-8") + b"\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self._records[rec.key] = rec
        self._identities[rec.planner] = rec.identity_digest
        return rec

    def _changed(self, identities: Mapping[str, PlannerIdentity]) -> list[str]:
        """Planners of ``identities`` whose stored trials have another identity."""
        return [
            name
            for name, identity in identities.items()
            if name in self._identities and self._identities[name] != identity.digest
        ]

    def _changed_message(
        self, changed: Sequence[str], identities: Mapping[str, PlannerIdentity]
    ) -> str:
        parts = []
        for name in changed:
            old = [r for r in self._records.values() if r.planner == name]
            new = identities[name]
            if old[0].planner_identity is None:
                what = (
                    f"{len(old)} trials of planner {name!r} without a recorded identity (schema-1 "
                    f"records of version {old[0].planner_version!r}); this run's {name!r} is "
                    f"{new.short} (version {new.version!r})"
                )
            else:
                before = PlannerIdentity.from_dict(old[0].planner_identity)
                diff = "; ".join(identity_differences(before, new))
                what = (
                    f"{len(old)} trials of planner {name!r} identity {before.short}; this run's "
                    f"{name!r} is {new.short}: {diff}"
                )
            parts.append(what)
        return (
            f"{self.path} holds " + "; and ".join(parts) + ". Results of a changed planner are "
            "never reused for it nor mixed with its new ones. Write into another directory "
            f"(--out), or run again with --rerun-changed (Python: rerun_changed=True) to move the "
            f"old trials to {self.path.with_name(SUPERSEDED_FILE)} and run those rows anew."
        )

    def _supersede(self, planner: str) -> None:
        """Move every stored trial of ``planner`` to :data:`SUPERSEDED_FILE`, atomically."""
        assert self._file is not None
        old = [r for r in self._records.values() if r.planner == planner]
        keep = [r for r in self._records.values() if r.planner != planner]
        archive = self.path.with_name(SUPERSEDED_FILE)
        lines = [canonical_json(r.to_dict()).encode("utf-8") + b"\n" for r in old]
        if not archive.exists():
            lines.insert(0, canonical_json(self.header.to_dict()).encode("utf-8") + b"\n")
        with open(archive, "ab") as fh:  # first the archive, so no trial is ever lost
            fh.write(b"".join(lines))
            fh.flush()
            os.fsync(fh.fileno())
        tmp = self.path.with_name(f".{RESULTS_FILE}.supersede.{os.getpid()}.tmp")
        with open(tmp, "wb") as fh:
            fh.write(canonical_json(self.header.to_dict()).encode("utf-8") + b"\n")
            fh.write(b"".join(canonical_json(r.to_dict()).encode("utf-8") + b"\n" for r in keep))
            fh.flush()
            os.fsync(fh.fileno())
        self._file.close()
        os.replace(tmp, self.path)
        _fsync_dir(self.path.parent)
        self._file = open(self.path, "ab")  # noqa: SIM115 - held until close()
        self._records = {r.key: r for r in keep}
        self._identities.pop(planner, None)
        self.superseded[planner] = len(old)
        log.warning(
            "%s: moved %d trials of planner %r to %s", self.path, len(old), planner, archive
        )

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
    return lock_directory(
        directory,
        _LOCK_FILE,
        StoreLockedError(
            f"{directory} is being written by another grasp-type-bench run; "
            "wait for it to finish or use another output directory"
        ),
    )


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
