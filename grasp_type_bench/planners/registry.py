"""The planner registry: built-ins by decorator, third-party plugins by entry point, one path.

Built-in planners register with ``@register_planner("name")`` when their module is imported
(:data:`BUILTIN_PLANNER_MODULES` lists those modules; they are imported on first look-up).
Third-party packages declare an entry point in the group :data:`ENTRY_POINT_GROUP`::

    [project.entry-points."grasp_type_bench.planners"]
    my-planner = "my_package.planner:MyPlanner"

Entry points are discovered lazily with :func:`importlib.metadata.entry_points`; both kinds end up
as the same registry entry (name, ``"module:attr"`` target, supplying distribution, loader), are
checked for duplicates by the same code and are constructed by the same :func:`make_planner`.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.metadata
import importlib.util
import inspect
import json
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cache
from typing import Any, TypeVar

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.planners.base import Planner
from grasp_type_bench.planners.errors import (
    DuplicatePlannerError,
    PlannerLoadError,
    UnknownPlannerError,
)

__all__ = [
    "BUILTIN_DISTRIBUTION",
    "BUILTIN_PLANNER_MODULES",
    "ENTRY_POINT_GROUP",
    "PlannerInfo",
    "PlannerRegistry",
    "available_planners",
    "check_planner_kwargs",
    "make_planner",
    "register_planner",
]

ENTRY_POINT_GROUP = "grasp_type_bench.planners"
#: Distribution name reported for planners shipped with this package.
BUILTIN_DISTRIBUTION = "grasp-type-bench"
#: Modules whose import registers the built-in planners (by the decorator). A module that does
#: not exist (a stage not built) is skipped.
BUILTIN_PLANNER_MODULES: tuple[str, ...] = (
    "grasp_type_bench.planners.heuristic",
    "grasp_type_bench.planners.oracle",
    "grasp_type_bench.learning.planner",
)
#: Planner names: lower case, starting with a letter; digits, ``-``, ``_`` and ``.`` allowed.
NAME_PATTERN = re.compile(r"^[a-z][a-z0-9_.-]*$")

T = TypeVar("T")


@dataclass(frozen=True)
class PlannerInfo:
    """What the registry knows about one planner, without constructing it.

    Attributes:
        name: Registry name.
        version: The planner's declared version.
        supported_types: Grasp types it plans.
        distribution: The installed distribution that supplied it (``"grasp-type-bench"`` for
            built-ins).
        target: ``"module:attr"`` of the class or factory.
        summary: First line of its docstring (may be empty).
    """

    name: str
    version: str
    supported_types: tuple[GraspType, ...]
    distribution: str
    target: str
    summary: str


@dataclass(frozen=True)
class _Entry:
    name: str
    target: str
    distribution: str
    load: Callable[[], Any]


@cache
def _module_distributions() -> dict[str, list[str]]:
    return dict(importlib.metadata.packages_distributions())


def _distribution_of(module: str) -> str:
    top = module.split(".")[0]
    if top == "grasp_type_bench":
        return BUILTIN_DISTRIBUTION
    dists = _module_distributions().get(top)
    return dists[0] if dists else f"(not installed: module {module})"


def _check_json_kwargs(name: str, kwargs: dict[str, Any]) -> None:
    for key, value in kwargs.items():
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError):
            raise ConfigError(
                f"planner {name!r}: keyword argument {key!r} must be JSON-serialisable "
                f"(str, int, float, bool, None, lists and dicts of them); got "
                f"{type(value).__name__} {value!r}"
            ) from None


class PlannerRegistry:
    """A registry of planner names → targets. The module functions use one shared instance.

    Args:
        group: Entry-point group scanned for plugins.
        builtin_modules: Modules imported before the first look-up (their decorators register).
    """

    def __init__(
        self,
        group: str = ENTRY_POINT_GROUP,
        builtin_modules: Iterable[str] = BUILTIN_PLANNER_MODULES,
    ) -> None:
        self.group = group
        self.builtin_modules = tuple(builtin_modules)
        self._entries: dict[str, _Entry] = {}
        self._discovered = False

    # -- registration (the one path) ---------------------------------------------------------
    def _add(self, entry: _Entry) -> None:
        if not NAME_PATTERN.match(entry.name):
            raise ConfigError(
                f"invalid planner name {entry.name!r} (target {entry.target}): names are lower "
                "case, start with a letter and use only a-z, 0-9, '-', '_', '.'"
            )
        old = self._entries.get(entry.name)
        if old is not None and old.target != entry.target:
            raise DuplicatePlannerError(
                f"planner name {entry.name!r} is registered twice: {old.target} (from "
                f"{old.distribution}) and {entry.target} (from {entry.distribution}); "
                "rename one of them"
            )
        if old is None:
            self._entries[entry.name] = entry

    def register(self, name: str, distribution: str | None = None) -> Callable[[T], T]:
        """Decorator registering a planner class (or factory) under ``name``."""

        def decorator(obj: T) -> T:
            module = getattr(obj, "__module__", "?")
            target = f"{module}:{getattr(obj, '__qualname__', repr(obj))}"
            dist = distribution or _distribution_of(module)
            self._add(_Entry(name, target, dist, lambda: obj))
            return obj

        return decorator

    def _discover(self) -> None:
        if self._discovered:
            return
        for module in self.builtin_modules:
            try:
                spec = importlib.util.find_spec(module)
            except ModuleNotFoundError:  # its stage (parent package) is not built
                spec = None
            if spec is not None:
                importlib.import_module(module)
        for ep in importlib.metadata.entry_points(group=self.group):
            dist = ep.dist.name if ep.dist is not None else "(unknown distribution)"
            self._add(_Entry(ep.name, ep.value, dist, ep.load))
        self._discovered = True

    # -- look-up -----------------------------------------------------------------------------
    def names(self) -> list[str]:
        """Sorted registered names (built-ins and discovered plugins)."""
        self._discover()
        return sorted(self._entries)

    def _entry(self, name: str) -> _Entry:
        self._discover()
        entry = self._entries.get(name)
        if entry is None:
            names = sorted(self._entries)
            close = difflib.get_close_matches(name, names, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            listed = ", ".join(repr(n) for n in names) or "(none)"
            raise UnknownPlannerError(f"unknown planner {name!r}; {hint}available: {listed}")
        return entry

    def _load(self, entry: _Entry) -> Any:
        try:
            return entry.load()
        except Exception as exc:
            raise PlannerLoadError(
                f"planner {entry.name!r}: cannot load {entry.target} (from {entry.distribution}): "
                f"{type(exc).__name__}: {exc}"
            ) from exc

    def info(self, name: str) -> PlannerInfo:
        """The :class:`PlannerInfo` of one planner (imports its module, constructs nothing)."""
        entry = self._entry(name)
        target = self._load(entry)
        missing = [a for a in ("version", "supported_types") if not hasattr(target, a)]
        if missing:
            raise PlannerLoadError(
                f"planner {name!r} ({entry.target} from {entry.distribution}) does not declare "
                f"{', '.join(missing)}: set them as class attributes (or attributes of the factory)"
            )
        try:
            types = tuple(parse_grasp_type(t) for t in target.supported_types)
        except (ConfigError, TypeError) as exc:
            raise PlannerLoadError(
                f"planner {name!r} ({entry.target}): invalid supported_types "
                f"{target.supported_types!r}: {exc}"
            ) from None
        doc = inspect.getdoc(target) or ""
        return PlannerInfo(
            name=name,
            version=str(target.version),
            supported_types=types,
            distribution=entry.distribution,
            target=entry.target,
            summary=doc.splitlines()[0] if doc else "",
        )

    def available(self) -> list[PlannerInfo]:
        """Info on every registered planner, sorted by name."""
        return [self.info(n) for n in self.names()]

    def check(self, name: str, **kwargs: Any) -> None:
        """Check a planner name and its keyword arguments without constructing it.

        The arguments are bound to the constructor's signature, then passed to the target's
        optional ``validate_kwargs(**kwargs)`` (a classmethod or function that raises on bad
        values, e.g. unknown options of a ``**options`` constructor), so a command can refuse
        bad input before any work starts.

        Raises:
            UnknownPlannerError: No planner of that name (lists the names, suggests one).
            ConfigError: A keyword argument is not JSON-serialisable or not accepted.
            PlannerLoadError: The target cannot be imported.
        """
        _check_json_kwargs(name, kwargs)
        entry = self._entry(name)
        target = self._load(entry)
        self._bind(entry, target, kwargs)
        validate = getattr(target, "validate_kwargs", None)
        if callable(validate):
            validate(**kwargs)

    def _bind(self, entry: _Entry, target: Any, kwargs: dict[str, Any]) -> None:
        try:
            inspect.signature(target).bind(**kwargs)
        except TypeError as exc:
            params = [p for p in inspect.signature(target).parameters if p not in ("self",)]
            hints = [
                f"{key!r} -> {close[0]!r}"
                for key in sorted(set(kwargs) - set(params))
                if (close := difflib.get_close_matches(key, params, n=1, cutoff=0.5))
            ]
            hint = f" (did you mean {', '.join(hints)}?)" if hints else ""
            raise ConfigError(
                f"planner {entry.name!r} ({entry.target}) rejects keyword arguments "
                f"{sorted(kwargs)}: {exc}{hint}; accepted: {', '.join(params) or '(none)'}"
            ) from None
        except ValueError:  # no signature (builtin callables): let the call decide
            pass

    def make(self, name: str, **kwargs: Any) -> Planner:
        """Construct the planner ``name`` from JSON-serialisable keyword arguments.

        Raises:
            UnknownPlannerError: No planner of that name (lists the names, suggests one).
            ConfigError: A keyword argument is not JSON-serialisable or not accepted.
            PlannerLoadError: The target cannot be imported or its product is not a Planner.
        """
        _check_json_kwargs(name, kwargs)
        entry = self._entry(name)
        target = self._load(entry)
        self._bind(entry, target, kwargs)
        planner = target(**kwargs)
        if not isinstance(planner, Planner):
            members = ("name", "version", "supported_types", "reset", "plan")
            lacking = [m for m in members if not hasattr(planner, m)]
            raise PlannerLoadError(
                f"planner {name!r} ({entry.target}) built a {type(planner).__name__} that is not a "
                f"Planner: missing {', '.join(lacking)}"
            )
        if planner.name != name:
            raise PlannerLoadError(
                f"planner registered as {name!r} ({entry.target}) reports name {planner.name!r}; "
                "the two must match"
            )
        return planner


_REGISTRY = PlannerRegistry()


def register_planner(name: str) -> Callable[[T], T]:
    """Class (or factory) decorator: register a built-in planner under ``name``.

    Raises:
        DuplicatePlannerError: Another target already has this name.
        ConfigError: The name is not a valid planner name.
    """
    return _REGISTRY.register(name)


def make_planner(name: str, **kwargs: Any) -> Planner:
    """Construct a registered planner from JSON-serialisable keyword arguments.

    Args:
        name: Registry name (see :func:`available_planners`).
        **kwargs: The planner's constructor arguments (must survive ``json.dumps``).

    Raises:
        UnknownPlannerError: No such name; the message lists the names and a did-you-mean.
        ConfigError: A keyword argument is not JSON-serialisable or not accepted.
        PlannerLoadError: The plugin cannot be imported or does not build a Planner.
    """
    return _REGISTRY.make(name, **kwargs)


def check_planner_kwargs(name: str, **kwargs: Any) -> None:
    """Check a planner name and keyword arguments without constructing the planner (see
    :meth:`PlannerRegistry.check`); what a command runs before any work starts.

    Raises:
        UnknownPlannerError: No such name; the message lists the names and a did-you-mean.
        ConfigError: A keyword argument is not JSON-serialisable, not accepted or invalid.
        PlannerLoadError: The plugin cannot be imported.
    """
    _REGISTRY.check(name, **kwargs)


def available_planners() -> list[PlannerInfo]:
    """Every registered planner (built-ins and installed plugins), sorted by name."""
    return _REGISTRY.available()
