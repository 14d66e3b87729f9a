"""Checks of user input that run before any work starts (the CLI calls them first).

A typo in a planner name, a protocol, an object id, a JSON option or a missing dataset should
stop a command at once, with one line that says what was wrong and what is valid, and leave no
results directory behind: not inside the first trial of a worker process. Each check here is
cheap: nothing is constructed, rendered or loaded beyond the planner modules and the catalog.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from grasp_type_bench.errors import ConfigError

__all__ = [
    "check_objects_available",
    "check_planners",
    "parse_json_object",
    "parse_object_ids",
    "resolve_protocol",
    "select_protocol_objects",
]


def parse_json_object(text: str | None, option: str) -> dict[str, Any] | None:
    """The JSON object of a command-line option (None stays None).

    Raises:
        ConfigError: ``text`` is not valid JSON, or not a JSON object.
    """
    if text is None:
        return None
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{option} is not valid JSON: {exc} (got {text!r})") from None
    if not isinstance(value, dict):
        raise ConfigError(f"{option} must be a JSON object, got {text!r}")
    return value


def check_planners(
    names: Sequence[str], planner_kwargs: Mapping[str, Any] | None = None
) -> dict[str, dict[str, Any]]:
    """Check planner names and their keyword arguments (``{name: {kwarg: value}}``) without
    constructing any planner; returns the kwargs per name.

    Raises:
        UnknownPlannerError: An unknown name (with a did-you-mean).
        ConfigError: Duplicate names, kwargs for a planner not run, a kwargs value that is not
            a JSON object, or a keyword the planner does not accept or rejects.
    """
    from grasp_type_bench.planners.registry import check_planner_kwargs

    if not names or len(set(names)) != len(names):
        raise ConfigError(f"planners must be distinct names, got {list(names)!r}")
    kwargs = dict(planner_kwargs or {})
    extra = sorted(set(kwargs) - set(names))
    if extra:
        raise ConfigError(
            f"--planner-kwargs names planners that are not run: {extra}; running {list(names)} "
            '(the option is {"planner name": {"keyword": value}})'
        )
    out: dict[str, dict[str, Any]] = {}
    for name in names:
        value = kwargs.get(name, {})
        if not isinstance(value, Mapping):
            raise ConfigError(
                f"--planner-kwargs[{name!r}] must be a JSON object of keyword arguments, "
                f"got {value!r}"
            )
        check_planner_kwargs(name, **dict(value))
        out[name] = dict(value)
    return out


def resolve_protocol(name: str) -> tuple[Any, str]:
    """The :class:`~grasp_type_bench.bench.protocol.BenchmarkProtocol` that ``--protocol``
    names (``auto``: YCB when its data root holds the paper objects), and why.

    Raises:
        UnknownProtocolError: An unknown name (with the registered names and a did-you-mean).
    """
    from grasp_type_bench.bench.cli import resolve_protocol_name
    from grasp_type_bench.bench.protocol import get_protocol

    resolved, why = resolve_protocol_name(name)
    return get_protocol(resolved), why


def select_protocol_objects(protocol: Any, objects: Sequence[str] | None) -> tuple[str, ...]:
    """The protocol's object ids, or those of ``objects`` (which must all be in it).

    Raises:
        ConfigError: An id that is not in the protocol (with a did-you-mean).
    """
    from grasp_type_bench.bench.runner import resolve_object_ids
    from grasp_type_bench.objects.catalog import suggest

    ids = resolve_object_ids(protocol)
    if objects is None:
        return ids
    if not objects:
        raise ConfigError("--objects is empty; give object ids separated by commas")
    for object_id in objects:
        if object_id not in ids:
            hint = suggest(object_id, ids)
            raise ConfigError(
                f"object {object_id!r} is not in protocol {protocol.name!r}.{hint} "
                f"Its objects: {', '.join(ids)}"
            )
    return tuple(objects)


def parse_object_ids(text: str) -> tuple[str, ...]:
    """``--objects`` of ``collect``: an object set name, or one or more comma-separated ids.

    Raises:
        UnknownObjectError: Neither a set nor known ids (with a did-you-mean).
    """
    from grasp_type_bench.objects.catalog import OBJECT_SETS, catalog, suggest
    from grasp_type_bench.objects.errors import UnknownObjectError

    name = text.strip()
    if name in OBJECT_SETS:
        return OBJECT_SETS[name]
    ids = tuple(part.strip() for part in text.split(",") if part.strip())
    if not ids:
        raise ConfigError(f"--objects {text!r} names no object set and no object ids")
    known = catalog()
    for object_id in ids:
        if object_id not in known and not object_id.startswith("bigbird/"):
            raise UnknownObjectError(
                f"--objects: {object_id!r} is neither an object set ({', '.join(OBJECT_SETS)}) "
                f"nor an object id.{suggest(object_id, (*OBJECT_SETS, *known))} List them with "
                "`grasp-type-bench objects`."
            )
    return ids


def check_objects_available(
    object_ids: Sequence[str],
    ycb_root: str | None = None,
    bigbird_root: str | None = None,
) -> None:
    """Check that every object's mesh can be found (dataset objects) without loading any.

    Raises:
        UnknownObjectError: An id not in the catalog.
        ObjectNotFoundError: A data root not set or not a directory, or an object missing from
            it; the message names where it looked and the command that fixes it.
    """
    from grasp_type_bench.objects.catalog import get_entry
    from grasp_type_bench.objects.datasets import find_bigbird_mesh, find_ycb_mesh

    for object_id in object_ids:
        entry = get_entry(object_id)
        if entry.source == "ycb":
            find_ycb_mesh(entry.dataset_name, ycb_root)
        elif entry.source == "bigbird":
            find_bigbird_mesh(entry.dataset_name, bigbird_root)
