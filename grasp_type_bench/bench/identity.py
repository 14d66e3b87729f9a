"""Planner identity: what a planner's results depend on, hashed, so that a change is never missed.

A planner's behaviour can change with its code (the planner's ``version`` string), the package
around it (the grasp-type-bench version: perception, inference), its model file (planners with a
``model_path``: the SHA-256 of the file's bytes) and its keyword arguments (``--planner-kwargs``).
:class:`PlannerIdentity` holds the four; its :attr:`~PlannerIdentity.digest` is the SHA-256 of
their canonical JSON. Every trial record carries the identity, and a results directory holding
records of another identity for the same planner name refuses the run before any trial starts
(:class:`~grasp_type_bench.bench.errors.PlannerChangedError`), unless the run is asked to set the
old rows aside and run them again (``rerun_changed``).

The runner computes the identity in the parent process, before it decides which trials are done:

* a trial function module may define ``planner_identity(name, kwargs) -> PlannerIdentity``
  (the synthetic trial function does; its planners are not registered);
* otherwise the planner is built from the registry (:func:`registered_identity`), which also
  checks the name and the keyword arguments before any work starts.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from grasp_type_bench.configs import canonical_json
from grasp_type_bench.errors import ConfigError

__all__ = [
    "IdentityFn",
    "PlannerIdentity",
    "file_sha256",
    "identity_differences",
    "identity_fn_for",
    "identity_of",
    "lenient_identity",
    "registered_identity",
]

#: Planner name and keyword arguments in, identity out.
IdentityFn = Callable[[str, Mapping[str, Any]], "PlannerIdentity"]

_FIELDS = ("planner", "version", "package_version", "model_sha256", "kwargs", "privileged")


@dataclass(frozen=True)
class PlannerIdentity:
    """Everything a planner's results depend on besides the protocol.

    Attributes:
        planner: Registry name.
        version: The planner's own version string (``planner.version``).
        package_version: grasp-type-bench version (perception, inference and the env live here).
        model_sha256: SHA-256 of the model file's bytes, or None for planners without one.
        kwargs: The keyword arguments the planner is built with (JSON values), as given.
        privileged: The planner sees privileged state (the true object pose: an oracle, class
            attribute ``privileged = True``); its rows are a ceiling, not a ranked entry.
    """

    planner: str
    version: str
    package_version: str
    model_sha256: str | None = None
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    privileged: bool = False

    def __post_init__(self) -> None:
        for name in ("planner", "version", "package_version"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise ConfigError(
                    f"planner identity {name} must be a non-empty string, got {value!r}"
                )
        if self.model_sha256 is not None and not isinstance(self.model_sha256, str):
            raise ConfigError(
                f"planner identity model_sha256 must be a string or None, got {self.model_sha256!r}"
            )
        if not isinstance(self.privileged, bool):
            raise ConfigError(
                f"planner identity privileged must be a bool, got {self.privileged!r}"
            )
        try:
            kwargs = json.loads(canonical_json(dict(self.kwargs)))
        except (TypeError, ValueError) as exc:
            raise ConfigError(
                f"planner {self.planner!r}: keyword arguments must be JSON values ({exc})"
            ) from None
        object.__setattr__(self, "kwargs", kwargs)

    @property
    def digest(self) -> str:
        """SHA-256 hex digest of the canonical JSON of the fields."""
        payload = {name: getattr(self, name) for name in _FIELDS}
        return hashlib.sha256(canonical_json(payload).encode("utf-8")).hexdigest()

    @property
    def short(self) -> str:
        """The first 8 hex digits of :attr:`digest` (for tables)."""
        return self.digest[:8]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: the fields plus ``digest``."""
        out: dict[str, Any] = {name: getattr(self, name) for name in _FIELDS}
        out["kwargs"] = dict(self.kwargs)
        out["digest"] = self.digest
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PlannerIdentity:
        """Inverse of :meth:`to_dict`; a ``digest`` that does not match the fields raises."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"a planner identity must be a JSON object, got {data!r}")
        unknown = sorted(set(data) - {*_FIELDS, "digest"})
        missing = [name for name in _FIELDS if name not in data and name != "privileged"]
        if unknown or missing:
            raise ConfigError(
                f"planner identity fields: missing {missing}, unknown {unknown}; "
                f"valid: {[*_FIELDS, 'digest']}"
            )
        identity = cls(**{name: data[name] for name in _FIELDS if name in data})
        if "digest" in data and data["digest"] != identity.digest:
            raise ConfigError(
                f"planner identity of {identity.planner!r}: stored digest {data['digest']!r} does "
                f"not match its fields (they hash to {identity.digest!r})"
            )
        return identity


def identity_differences(old: PlannerIdentity, new: PlannerIdentity) -> list[str]:
    """What differs between two identities, as ``"field old -> new"`` texts."""
    out = []
    for name in _FIELDS[1:]:
        a, b = getattr(old, name), getattr(new, name)
        if a != b:
            if name == "model_sha256":
                a, b = (x[:12] if isinstance(x, str) else x for x in (a, b))
            if name == "kwargs":
                a, b = canonical_json(dict(a)), canonical_json(dict(b))
            out.append(f"{name} {a} -> {b}")
    return out


@functools.lru_cache(maxsize=64)
def _file_sha256(path: str, size: int, mtime_ns: int) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def file_sha256(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes (memoised per path, size and modification time)."""
    resolved = Path(path).resolve()
    stat = resolved.stat()
    return _file_sha256(str(resolved), stat.st_size, stat.st_mtime_ns)


def _package_version() -> str:
    from grasp_type_bench import __version__

    return str(__version__)


def identity_of(planner: Any, name: str, kwargs: Mapping[str, Any]) -> PlannerIdentity:
    """The identity of a constructed planner (reads ``version`` and, if set, ``model_path``)."""
    model_path = getattr(planner, "model_path", None)
    model_sha = None
    if model_path is not None:
        try:
            model_sha = file_sha256(model_path)
        except OSError as exc:
            raise ConfigError(
                f"planner {name!r}: cannot read its model file {model_path} to identify it: {exc}"
            ) from None
    return PlannerIdentity(
        planner=name,
        version=str(getattr(planner, "version", "") or "unversioned"),
        package_version=_package_version(),
        model_sha256=model_sha,
        kwargs=dict(kwargs),
        privileged=bool(getattr(planner, "privileged", False)),
    )


def registered_identity(name: str, kwargs: Mapping[str, Any]) -> PlannerIdentity:
    """Build the registered planner ``name`` with ``kwargs`` and return its identity.

    Raises:
        UnknownPlannerError: No such planner (the message lists the names).
        ConfigError: The keyword arguments are not accepted.
    """
    from grasp_type_bench.planners import make_planner

    return identity_of(make_planner(name, **dict(kwargs)), name, kwargs)


def lenient_identity(name: str, kwargs: Mapping[str, Any]) -> PlannerIdentity:
    """:func:`registered_identity` for registered names; others get version ``"unregistered"``.

    For trial functions of the caller's own that run planners outside the registry.
    """
    from grasp_type_bench.planners import available_planners

    if name in {info.name for info in available_planners()}:
        return registered_identity(name, kwargs)
    return PlannerIdentity(name, "unregistered", _package_version(), None, dict(kwargs))


def identity_fn_for(trial_fn: str | Callable[..., Any] | None) -> IdentityFn:
    """The identity function that goes with a trial function (see the module docstring).

    None (the real trial function) gives :func:`registered_identity`; a trial function whose
    module defines ``planner_identity`` gives that; any other gives :func:`lenient_identity`.
    """
    if trial_fn is None:
        return registered_identity
    from grasp_type_bench.bench._worker import resolve_trial_fn

    fn = resolve_trial_fn(trial_fn)  # imports it: a bad spec fails here, before any work
    module = importlib.import_module(getattr(fn, "__module__", None) or "builtins")
    hook = getattr(module, "planner_identity", None)
    return hook if callable(hook) else lenient_identity
