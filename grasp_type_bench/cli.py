"""The ``grasp-type-bench`` command line. The only module of the package that prints.

Each stage contributes its subcommands through a ``register(subparsers)`` function in its own
``cli`` module; heavy imports happen inside the command functions so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from grasp_type_bench import __version__
from grasp_type_bench.errors import GraspTypeBenchError

__all__ = ["build_parser", "main"]

#: Modules that contribute subcommands, in help order.
COMMAND_MODULES: tuple[str, ...] = (
    "grasp_type_bench.sim.cli",
    "grasp_type_bench.objects.cli",
    "grasp_type_bench.planners.cli",
    "grasp_type_bench.learning.cli",
    "grasp_type_bench.bench.cli",
    "grasp_type_bench.bench.show_cli",
)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every stage's subcommands."""
    parser = argparse.ArgumentParser(
        prog="grasp-type-bench",
        description="MuJoCo benchmark for multi-fingered grasp planning with grasp types.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    try:
        return int(func(args) or 0)
    except GraspTypeBenchError as exc:
        print(f"grasp-type-bench {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
