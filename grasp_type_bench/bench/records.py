"""The trial record: one JSON line per benchmark trial, the source of truth for every table.

Tables and plots are recomputed from these records, never from stored averages. The unique key of
a trial is ``(planner, requested_type, object_id, pose_index, trial_index)``; the planner's
identity (:mod:`.identity`: version, package version, model hash, keyword arguments) is stored
with it, and a results directory holds one identity per planner name.

Schema versions: 2 (current) adds ``planner_identity``; records of schema 1 (no identity) are
still read (``planner_identity`` is None) so old results keep their reports, but no run appends
to a directory holding them without setting them aside first (``rerun_changed``).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.metadata
import math
import platform
import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from grasp_type_bench.bench.errors import RecordSchemaError
from grasp_type_bench.grasp_types import GraspType

__all__ = [
    "EXECUTED_TYPES",
    "FAILURE_REASONS",
    "NONDETERMINISTIC_FIELDS",
    "PROVENANCE_KEYS",
    "READABLE_SCHEMA_VERSIONS",
    "RECORD_SCHEMA_VERSION",
    "TrialKey",
    "TrialRecord",
    "collect_provenance",
]

#: Version of the record layout below (written by this version).
RECORD_SCHEMA_VERSION = 2
#: Versions readers accept: 1 (no ``planner_identity``) and 2.
READABLE_SCHEMA_VERSIONS: tuple[int, ...] = (1, 2)

#: The env's closed list of failure reasons; ``"none"`` exactly when the trial succeeded.
FAILURE_REASONS: tuple[str, ...] = (
    "none",
    "unreachable",
    "pregrasp_collision",
    "approach_collision",
    "no_contact",
    "lift_failed",
    "wrong_type",
    "sim_unstable",
    "planning_failed",
    "segmentation_failed",
    "no_feasible_plan",
)

GRASP_TYPE_LABELS: tuple[str, ...] = tuple(t.label for t in GraspType)
#: Executed grasp type: a grasp type label, or ``"none"`` when no grasp was held.
EXECUTED_TYPES: tuple[str, ...] = (*GRASP_TYPE_LABELS, "none")

#: Keys every record's provenance dict carries.
PROVENANCE_KEYS: tuple[str, ...] = (
    "package_version",
    "mujoco_version",
    "numpy_version",
    "git_revision",
    "python_version",
    "platform",
    "asset_hashes",
    "physics_protocol",
)

#: Measured durations: they differ between reruns, so result comparisons leave them out.
NONDETERMINISTIC_FIELDS: tuple[str, ...] = ("planning_time_s", "wall_time_s")

#: (planner, requested_type, object_id, pose_index, trial_index)
TrialKey = tuple[str, str, str, int, int]


def _fail(field: str, value: Any, valid: str) -> RecordSchemaError:
    return RecordSchemaError(f"trial record field {field!r}: got {value!r}; valid: {valid}")


@dataclass(frozen=True)
class TrialRecord:
    """Outcome of one benchmark trial, validated at construction.

    Attributes:
        schema_version: :data:`RECORD_SCHEMA_VERSION`.
        protocol_name: Name of the protocol the trial belongs to.
        protocol_hash: :meth:`BenchmarkProtocol.hash` of that protocol.
        planner: Registry name of the planner (``"type-aware"``).
        planner_version: Version string of the planner (code and model).
        requested_type: Grasp type asked for: ``"precision"`` or ``"power"``.
        object_id: Object id.
        pose_index: Index of the seeded pose, ``0 <= pose_index < poses_per_object``.
        trial_index: Index of the repeat, ``0 <= trial_index < trials_per_cell``.
        pose_seed: Seed of the object pose.
        planner_seed: Seed handed to the planner.
        planned_type: Type the planner planned, a grasp type label or ``"none"`` (no plan).
        executed_type: Type the hand executed (from contacts), or ``"none"``.
        lift_success: The object ended lifted (paper: "successful lift").
        in_hand: The object was still in the hand at the end of the hold.
        type_match: ``executed_type == requested_type``.
        success: Successful lift with the requested type (paper Sec. IV-B).
        failure_reason: One of :data:`FAILURE_REASONS`; ``"none"`` exactly when ``success``.
        planning_time_s: Planner wall time [s].
        sim_time_s: Simulated time of the trial [s].
        wall_time_s: Wall time of the whole trial [s].
        score: The planner's own score of its plan (e.g. success probability), or None.
        diagnostics: Free JSON-serialisable details.
        provenance: Versions and hashes, keys :data:`PROVENANCE_KEYS`.
        planner_identity: :meth:`PlannerIdentity.to_dict` of the planner that ran the trial
            (``digest``, ``version``, ``package_version``, ``model_sha256``, ``kwargs``); None
            only in records of schema 1.
    """

    schema_version: int
    protocol_name: str
    protocol_hash: str
    planner: str
    planner_version: str
    requested_type: str
    object_id: str
    pose_index: int
    trial_index: int
    pose_seed: int
    planner_seed: int
    planned_type: str
    executed_type: str
    lift_success: bool
    in_hand: bool
    type_match: bool
    success: bool
    failure_reason: str
    planning_time_s: float
    sim_time_s: float
    wall_time_s: float
    score: float | None
    diagnostics: dict[str, Any]
    provenance: dict[str, Any]
    planner_identity: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.schema_version not in READABLE_SCHEMA_VERSIONS:
            raise _fail("schema_version", self.schema_version, str(RECORD_SCHEMA_VERSION))
        self._check_identity()
        for name in ("protocol_name", "protocol_hash", "planner", "planner_version", "object_id"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise _fail(name, getattr(self, name), "a non-empty string")
        for name in ("pose_index", "trial_index", "pose_seed", "planner_seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise _fail(name, value, "an integer >= 0")
        self._check_types_and_flags()
        for name in ("planning_time_s", "sim_time_s", "wall_time_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
                raise _fail(name, value, "a finite number >= 0 [s]")
            object.__setattr__(self, name, float(value))
        if self.score is not None:
            if isinstance(self.score, bool) or not isinstance(self.score, (int, float)):
                raise _fail("score", self.score, "a finite number or null")
            if not math.isfinite(self.score):
                raise _fail("score", self.score, "a finite number or null")
            object.__setattr__(self, "score", float(self.score))
        if not isinstance(self.diagnostics, dict):
            raise _fail("diagnostics", self.diagnostics, "a dict")
        self._check_provenance()

    def _check_identity(self) -> None:
        if self.schema_version == 1:
            if self.planner_identity is not None:
                raise _fail("planner_identity", self.planner_identity, "absent in schema 1")
            return
        from grasp_type_bench.bench.identity import PlannerIdentity
        from grasp_type_bench.errors import ConfigError

        try:
            identity = PlannerIdentity.from_dict(self.planner_identity)  # type: ignore[arg-type]
        except ConfigError as exc:
            raise _fail("planner_identity", self.planner_identity, str(exc)) from None
        if identity.planner != self.planner or identity.version != self.planner_version:
            raise _fail(
                "planner_identity",
                {"planner": identity.planner, "version": identity.version},
                f"the record's planner {self.planner!r} and planner_version "
                f"{self.planner_version!r}",
            )
        object.__setattr__(self, "planner_identity", identity.to_dict())

    @property
    def identity_digest(self) -> str | None:
        """The planner identity's digest (None for schema-1 records)."""
        return None if self.planner_identity is None else str(self.planner_identity["digest"])

    def _check_types_and_flags(self) -> None:
        if self.requested_type not in GRASP_TYPE_LABELS:
            raise _fail("requested_type", self.requested_type, ", ".join(GRASP_TYPE_LABELS))
        for name in ("planned_type", "executed_type"):
            if getattr(self, name) not in EXECUTED_TYPES:
                raise _fail(name, getattr(self, name), ", ".join(EXECUTED_TYPES))
        for name in ("lift_success", "in_hand", "type_match", "success"):
            if not isinstance(getattr(self, name), bool):
                raise _fail(name, getattr(self, name), "true or false")
        if self.failure_reason not in FAILURE_REASONS:
            raise _fail("failure_reason", self.failure_reason, ", ".join(FAILURE_REASONS))
        if self.type_match != (self.executed_type == self.requested_type):
            raise _fail(
                "type_match",
                self.type_match,
                f"executed_type == requested_type "
                f"({self.executed_type!r} vs {self.requested_type!r})",
            )
        if self.success and not (self.lift_success and self.type_match):
            raise _fail("success", self.success, "false unless lift_success and type_match")
        if self.success != (self.failure_reason == "none"):
            raise _fail(
                "failure_reason",
                self.failure_reason,
                "'none' exactly when success is true (success="
                f"{self.success}); otherwise one of {', '.join(FAILURE_REASONS[1:])}",
            )

    def _check_provenance(self) -> None:
        if not isinstance(self.provenance, dict):
            raise _fail("provenance", self.provenance, f"a dict with keys {list(PROVENANCE_KEYS)}")
        missing = [k for k in PROVENANCE_KEYS if k not in self.provenance]
        if missing:
            raise _fail("provenance", sorted(self.provenance), f"must contain {missing}")
        if not isinstance(self.provenance["asset_hashes"], dict):
            raise _fail("provenance.asset_hashes", self.provenance["asset_hashes"], "a dict")

    @property
    def key(self) -> TrialKey:
        """The unique key ``(planner, requested_type, object_id, pose_index, trial_index)``."""
        return (
            self.planner,
            self.requested_type,
            self.object_id,
            self.pose_index,
            self.trial_index,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every field (schema 1: without ``planner_identity``, as read)."""
        out = dataclasses.asdict(self)
        if self.schema_version == 1:
            out.pop("planner_identity")
        return out

    def comparable_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` without the measured durations (:data:`NONDETERMINISTIC_FIELDS`)."""
        out = self.to_dict()
        for name in NONDETERMINISTIC_FIELDS:
            out.pop(name)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrialRecord:
        """Validate and build a record; missing or unknown fields raise RecordSchemaError."""
        if not isinstance(data, Mapping):
            raise RecordSchemaError(
                f"a trial record must be a JSON object, got {type(data).__name__}"
            )
        version = data.get("schema_version")
        if version not in READABLE_SCHEMA_VERSIONS:
            readable = " and ".join(map(str, READABLE_SCHEMA_VERSIONS))
            raise RecordSchemaError(
                f"trial record schema_version {version!r} is not supported; this version of "
                f"grasp-type-bench reads schema_version {readable} (a newer version wrote it: "
                "upgrade grasp-type-bench)"
            )
        names = [f.name for f in dataclasses.fields(cls)]
        if version == 1:
            names.remove("planner_identity")
        missing = [n for n in names if n not in data]
        unknown = sorted(set(data) - set(names))
        if missing or unknown:
            raise RecordSchemaError(
                f"trial record fields do not match the schema: missing {missing}, unknown {unknown}"
            )
        return cls(**{n: data[n] for n in names})


@functools.cache
def _dist_version(name: str) -> str | None:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None


@functools.cache
def _git_revision() -> str | None:
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    dirty = subprocess.run(
        ["git", "--no-optional-locks", "-C", str(root), "status", "--porcelain", "-uno"],
        capture_output=True,
        text=True,
        timeout=5,
        check=False,
    )
    suffix = "-dirty" if dirty.returncode == 0 and dirty.stdout.strip() else ""
    return out.stdout.strip() + suffix


def collect_provenance(
    physics_protocol: str, asset_hashes: Mapping[str, str] | None = None
) -> dict[str, Any]:
    """Provenance dict for a trial record (keys :data:`PROVENANCE_KEYS`).

    Args:
        physics_protocol: Name or hash of the physics protocol the trial ran under.
        asset_hashes: SHA-256 of every asset the trial loaded, by asset name.
    """
    return {
        **_static_provenance(),
        "asset_hashes": dict(asset_hashes or {}),
        "physics_protocol": physics_protocol,
    }


@functools.cache
def _static_provenance() -> dict[str, Any]:
    """The parts of provenance that do not change within a process (looked up once: the
    distribution look-ups scan ``sys.path``, ~50 ms a record)."""
    from grasp_type_bench import __version__

    return {
        "package_version": __version__,
        "mujoco_version": _dist_version("mujoco"),
        "numpy_version": _dist_version("numpy"),
        "git_revision": _git_revision(),
        "python_version": platform.python_version(),
        "platform": f"{sys.platform}-{platform.machine()}",
        "blas": _blas_backends(),
    }


def _blas_backends() -> str:
    """The BLAS libraries loaded in this process with the kernel each chose, e.g.
    ``"openblas 0.3.30 SkylakeX; openblas 0.3.31 SkylakeX"`` (numpy's and scipy's): the CPU's
    SIMD level picks the kernel, and outcomes can depend on it (docs/performance.md,
    "BLAS kernels"), so a record shows which ran.
    Informative only: not one of the required :data:`PROVENANCE_KEYS`.
    """
    import numpy  # noqa: F401  (load the libraries whose kernels are reported)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info

    found = sorted(
        {
            f"{info.get('internal_api')} {info.get('version')} {info.get('architecture')}"
            for info in threadpool_info()
            if info.get("user_api") == "blas"
        }
    )
    return "; ".join(found) or "unknown"
