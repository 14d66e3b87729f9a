"""Command line of the planners stage: ``grasp-type-bench planners`` lists the registered planners.

The registry (and with it every plugin) is imported inside the handler so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

__all__ = ["format_planner_table", "register"]

_HEADERS = ("name", "version", "types", "distribution")


def register(subparsers: Any) -> None:
    """Add the ``planners`` subcommand to the top-level parser."""
    p = subparsers.add_parser(
        "planners",
        help="list the registered grasp planners (built-in and plugins)",
        description=(
            "List every planner the registry finds: the built-ins and those installed by other "
            "packages through the 'grasp_type_bench.planners' entry-point group, with their "
            "version, the grasp types they plan and the distribution that supplied them."
        ),
    )
    p.add_argument("--json", action="store_true", help="print a JSON list instead of a table")
    p.set_defaults(func=_list_planners)


def format_planner_table(rows: list[tuple[str, str, str, str]]) -> str:
    """Plain-text table of ``(name, version, types, distribution)`` rows, columns aligned."""
    table = [_HEADERS, *rows]
    widths = [max(len(r[c]) for r in table) for c in range(len(_HEADERS))]
    lines = [
        "  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip() for r in table
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _list_planners(args: argparse.Namespace) -> int:
    from grasp_type_bench.planners.registry import available_planners

    infos = available_planners()
    if args.json:
        data = [
            {
                "name": i.name,
                "version": i.version,
                "supported_types": [t.label for t in i.supported_types],
                "distribution": i.distribution,
                "target": i.target,
                "summary": i.summary,
            }
            for i in infos
        ]
        print(json.dumps(data, indent=2))
        return 0
    rows = [
        (i.name, i.version, ",".join(t.label for t in i.supported_types), i.distribution)
        for i in infos
    ]
    print(format_planner_table(rows))
    return 0
