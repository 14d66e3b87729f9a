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

    c = subparsers.add_parser(
        "check-planner",
        help="check a planner (built-in or plugin) against the planner contract",
        description="Build the planner, plan on real observations of built-in objects and check "
        "what the benchmark relies on: name, version and supported types, a GraspPlan of the "
        "requested type for every supported type, an action the env accepts, determinism for a "
        "seed, and the errors for unsupported and unknown types. Exits 1 when a check fails.",
    )
    c.add_argument("name", help="registered planner name")
    c.add_argument("--planner-kwargs", default=None, help="JSON object of constructor arguments")
    c.add_argument("--seed", type=int, default=0, help="seed of the determinism checks [0]")
    c.set_defaults(func=_check_planner)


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


def _check_planner(args: argparse.Namespace) -> int:
    from grasp_type_bench import preflight
    from grasp_type_bench.planners.contract import check_planner

    kwargs = preflight.parse_json_object(args.planner_kwargs, "--planner-kwargs") or {}
    preflight.check_planners([args.name], {args.name: kwargs})
    report = check_planner(args.name, kwargs, seed=args.seed)
    print("\n".join(report.lines()))
    return 0 if report.ok else 1
