"""``grasp-type-bench bench`` and ``grasp-type-bench report``: run a benchmark, tabulate results."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["register", "resolve_protocol_name"]


def _label_override(text: str) -> tuple[str, str]:
    object_id, sep, label = text.partition("=")
    if not sep or not object_id or not label:
        raise argparse.ArgumentTypeError(f"expected OBJECT_ID=LABEL, got {text!r}")
    return object_id, label


def _csv_list(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def register(subparsers: Any) -> None:
    """Add the ``bench`` and ``report`` subcommands."""
    bench = subparsers.add_parser(
        "bench",
        help="run a benchmark protocol (resumable) and print the leaderboard",
        description="Run every (planner, type, object, pose) trial of a protocol into a results "
        "directory. An interrupted run resumes where it stopped; a directory holding another "
        "protocol's results is refused.",
    )
    bench.add_argument(
        "--protocol",
        default="auto",
        help="registered protocol name; 'auto' (default): 'paper' on the YCB objects when the "
        "YCB data root (GRASP_TYPE_BENCH_YCB) holds them, else 'paper-builtin' on the built-in "
        "stand-ins",
    )
    bench.add_argument(
        "--planners",
        type=_csv_list,
        default=["type-aware", "type-free", "heuristic"],
        help="comma-separated planner names (default: type-aware,type-free,heuristic)",
    )
    bench.add_argument("--objects", type=_csv_list, default=None, help="run only these object ids")
    bench.add_argument("--out", default="results", help="results directory (default: ./results)")
    bench.add_argument("--backend", default="local", choices=("local", "ray", "serial"))
    bench.add_argument("--address", default=None, help="Ray cluster address (--backend ray)")
    bench.add_argument("--workers", type=int, default=None, help="worker processes (local backend)")
    bench.add_argument(
        "--planner-kwargs",
        default=None,
        help="JSON object of keyword arguments per planner name, e.g. "
        '\'{"heuristic": {"thumb_j0": 0.6}}\'',
    )
    bench.add_argument(
        "--trial-fn",
        default=None,
        help="trial function 'module:function' (default: grasp_type_bench.bench.trial:run_trial;"
        " grasp_type_bench.bench.synthetic:synthetic_trial runs the machinery without a simulator)",
    )
    bench.add_argument(
        "--rerun-changed",
        action="store_true",
        help="when DIR holds a planner's trials under another identity (version, package, model "
        "file or --planner-kwargs), move them to DIR/superseded.jsonl and run those rows again "
        "(default: refuse, naming what changed)",
    )
    bench.add_argument("--no-progress", action="store_true", help="no progress bar")
    bench.add_argument(
        "--no-report", action="store_true", help="do not write the report afterwards"
    )
    bench.add_argument("--no-plots", action="store_true", help="report without the charts")
    bench.add_argument("--format", default="md", choices=("md", "csv", "json", "latex"))
    bench.set_defaults(func=_bench)

    report = subparsers.add_parser(
        "report",
        help="tables, charts and an HTML report of a results directory",
        description="Recompute every metric from the trial records of DIR, write "
        "report.{md,csv,json,tex}, per-table CSVs, charts (PNG, SVG) and report.html, and print "
        "the leaderboard.",
    )
    report.add_argument(
        "results_dir", metavar="DIR", help="results directory (holds results.jsonl)"
    )
    report.add_argument("--format", default="md", choices=("md", "csv", "json", "latex"),
                        help="format of the printed leaderboard (default: md)")  # fmt: skip
    report.add_argument("--out", default=None, help="where to write the files (default: DIR)")
    report.add_argument(
        "--object-label",
        type=_label_override,
        action="append",
        default=[],
        metavar="ID=LABEL",
        help="table label of an object id (repeatable)",
    )
    report.add_argument("--no-plots", action="store_true", help="skip the charts")
    report.add_argument(
        "--stills",
        action="store_true",
        help="show one success and one failure per planner in report.html, re-run from their "
        "records (a few seconds per trial)",
    )
    report.set_defaults(func=_report)


def _print_report(
    results_dir: str,
    out: str | None,
    fmt: str,
    labels: dict[str, str],
    plots: bool,
    stills: bool = False,
) -> None:
    from grasp_type_bench.bench.formats import render
    from grasp_type_bench.bench.report import write_report

    files = write_report(results_dir, out, label_overrides=labels, plots=plots, stills=stills)
    # the summary sentence first, then the ranking and the per-type leaderboard
    sys.stdout.write(render(files.report, fmt, ["ranking", "leaderboard"]))
    print(f"report written to {files.out_dir} ({', '.join(sorted(files.paths))})", file=sys.stderr)


def resolve_protocol_name(name: str) -> tuple[str, str]:
    """The protocol ``--protocol`` names, and why: ``auto`` picks YCB or built-in objects."""
    if name != "auto":
        return name, "as requested"
    from grasp_type_bench.objects import get_entry, object_set, ycb_available
    from grasp_type_bench.paths import ENV_YCB

    # Objects whose catalog entry is a YCB mesh (the chips can and the two non-YCB objects are
    # built-in shapes in every protocol).
    ycb_ids = [i for i in object_set("paper") if get_entry(i).source == "ycb"]
    missing = [i for i in ycb_ids if not ycb_available(i)]
    if not missing:
        return "paper", "the YCB data root holds every paper object"
    return "paper-builtin", (
        f"YCB meshes not found for {', '.join(missing)} (set {ENV_YCB} to the YCB data root "
        "for the 'paper' protocol); using the built-in stand-ins"
    )


def _bench(args: argparse.Namespace) -> int:
    from grasp_type_bench import preflight

    # Every check before any work: a typo stops the command here, with no results directory.
    planner_kwargs = preflight.parse_json_object(args.planner_kwargs, "--planner-kwargs")
    protocol, why = preflight.resolve_protocol(args.protocol)
    objects = preflight.select_protocol_objects(protocol, args.objects)
    if args.trial_fn is None:  # the real trial: registered planners on the protocol's objects
        preflight.check_planners(args.planners, planner_kwargs)
        preflight.check_objects_available(objects)
    print(f"protocol {protocol.name!r}: {why}", file=sys.stderr)

    from grasp_type_bench.bench.runner import run_benchmark

    summary = run_benchmark(
        protocol.name,
        args.planners,
        args.out,
        backend=args.backend,
        workers=args.workers,
        trial_fn=args.trial_fn,
        progress=not args.no_progress,
        objects=args.objects,
        planner_kwargs=planner_kwargs,
        address=args.address,
        rerun_changed=args.rerun_changed,
    )
    for planner, n in summary.superseded.items():
        print(f"planner {planner!r} changed: moved its {n} earlier trials to "
              f"{summary.results_path.with_name('superseded.jsonl')}", file=sys.stderr)  # fmt: skip
    decomposed = [o for o, cache in summary.prepared.items() if cache == "miss"]
    if decomposed:
        print(f"decomposed and cached {len(decomposed)} meshes: {', '.join(decomposed)}",
              file=sys.stderr)  # fmt: skip
    if summary.recovered_torn_bytes:
        print(f"recovered from an interrupted write: dropped a torn last line of "
              f"{summary.recovered_torn_bytes} bytes", file=sys.stderr)  # fmt: skip
    print(
        f"{summary.n_run} trials run, {summary.n_skipped} already done, of {summary.n_tasks} "
        f"in {summary.wall_time_s:.1f} s -> {summary.results_path}",
        file=sys.stderr,
    )
    if not args.no_report:
        _print_report(str(args.out), None, args.format, {}, plots=not args.no_plots)
    return 0


def _report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from grasp_type_bench.bench.errors import ResultsNotFoundError

    results = Path(args.results_dir) / "results.jsonl"
    if not results.is_file():  # before the report machinery is imported
        raise ResultsNotFoundError(
            f"no benchmark results in {Path(args.results_dir)}: looked for {results}. "
            "Run `grasp-type-bench bench --out DIR` first"
        )
    _print_report(
        args.results_dir,
        args.out,
        args.format,
        dict(args.object_label),
        plots=not args.no_plots,
        stills=args.stills,
    )
    return 0
