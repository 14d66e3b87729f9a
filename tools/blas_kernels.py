"""Do results depend on the CPU's BLAS kernel? Run a protocol under several kernels, compare.

OpenBLAS picks its kernels by CPU (SkylakeX, Haswell, ...); ``OPENBLAS_CORETYPE`` forces one.
This runs ``grasp-type-bench bench`` into a scratch directory with the default kernel and then
with each ``--coretype``, and prints every record field that differs (the ``blas``
provenance field, which names the kernel, and measured durations are left out), then the
differing table files. The planner's own values (``score`` and ``diagnostics.plan``:
perception's box, MAP objectives, θ before its conversion to a plan) may differ in the last
bits; everything else (the executed action ``diagnostics.action``, the trial's outcome and its
measurements) must not. Exit status 1 when anything but planner diagnostics differs; with
``--strict``, when anything differs at all (planning is BLAS-free, so the planner's values must
have the same bits too).

``--coretype`` (comma-separated) defaults to every kernel this CPU runs (SkylakeX, Haswell,
Sandybridge; ``grasp_type_bench._linalg.runnable_blas_kernels``); the default run is made
without ``OPENBLAS_CORETYPE``, so one of them is usually the default kernel itself.

    .venv/bin/python tools/blas_kernels.py --protocol smoke --objects builtin/mustard_bottle
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

TABLES = ("per_object_success.csv", "per_object_lift.csv", "confusion.csv", "failures.csv")


def _bench(out: Path, args: argparse.Namespace, coretype: str | None) -> None:
    env = {**os.environ}
    env.pop("OPENBLAS_CORETYPE", None)
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    argv = ["bench", "--protocol", args.protocol, "--planners", args.planners]
    if args.objects:
        argv += ["--objects", args.objects]
    argv += ["--workers", str(args.workers), "--no-progress", "--no-plots", "--out", str(out)]
    subprocess.run([sys.executable, "-m", "grasp_type_bench.cli", *argv], env=env, check=True)


def _records(out: Path) -> dict[Any, dict[str, Any]]:
    from grasp_type_bench.bench.store import read_results

    found = {}
    for record in read_results(out).records:
        data = record.comparable_dict()
        data["provenance"].pop("blas", None)
        found[record.key] = data
    return found


def _planner_value(line: str) -> bool:
    """A planner's own value (its score and diagnostics), not the executed action
    (``diagnostics.action``) or the trial."""
    return line.startswith((".score:", ".diagnostics.plan."))


def _diff(a: Any, b: Any, path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        return [
            d
            for k in sorted(set(a) | set(b), key=str)
            for d in _diff(a.get(k), b.get(k), f"{path}.{k}")
        ]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in _diff(x, y, f"{path}[{i}]")
        ]
    return [] if a == b else [f"{path}: {a!r} vs {b!r}"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--protocol", default="smoke")
    parser.add_argument("--planners", default="type-aware,type-free,heuristic")
    parser.add_argument("--objects", default="")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--coretype", default="")
    parser.add_argument(
        "--strict", action="store_true", help="planner values count as differences too"
    )
    args = parser.parse_args()
    if not args.coretype:
        from grasp_type_bench._linalg import runnable_blas_kernels

        args.coretype = ",".join(runnable_blas_kernels())
    with tempfile.TemporaryDirectory() as tmp:
        default = Path(tmp) / "default"
        _bench(default, args, None)
        status = 0
        for coretype in args.coretype.split(","):
            print(f"default kernel against OPENBLAS_CORETYPE={coretype}")
            other = Path(tmp) / coretype
            _bench(other, args, coretype)
            status = max(status, _compare(args, default, other))
    return status


def _compare(args: argparse.Namespace, default: Path, other: Path) -> int:
    a, b = _records(default), _records(other)
    differing = beyond_plan = 0
    for key in sorted(a, key=str):
        lines = _diff(a[key], b.get(key))
        if lines:
            differing += 1
            beyond_plan += args.strict or any(not _planner_value(ln) for ln in lines)
            outcome = (a[key]["success"], a[key]["failure_reason"])
            other_outcome = (b[key]["success"], b[key]["failure_reason"])
            print(f"{key}: {len(lines)} fields differ; outcome {outcome} vs {other_outcome}")
            shown = [ln for ln in lines if not _planner_value(ln)] or lines
            for line in shown[:8]:
                print(f"    {line}")
    tables = [n for n in TABLES if (default / n).read_text() != (other / n).read_text()]
    what = "in all" if args.strict else "beyond the planner's diagnostics"
    print(
        f"{differing} of {len(a)} records differ, {beyond_plan} {what} (action, outcome, "
        f"trial measurements); tables differing: {tables or 'none'}"
    )
    return 1 if beyond_plan or tables else 0


if __name__ == "__main__":
    sys.exit(main())
