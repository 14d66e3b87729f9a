"""Benchmark the object pipeline: CoACD time and hull count per paper object, cached load time.

Usage::

    GRASP_TYPE_BENCH_YCB=/path/to/ycb OMP_NUM_THREADS=1 \\
        .venv/bin/python benchmarks/bench_objects.py [--set paper] [--repeats 5] [--json out.json]

Each object is loaded once into an empty temporary cache (a miss: mesh load, CoACD, mass
properties, resting poses, cache write) and then ``--repeats`` times from the cache (hits). Built-in
objects are generated from convex parts and never decomposed. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from typing import Any

from grasp_type_bench.objects import CoacdParams, get_entry, load_object, object_set
from grasp_type_bench.objects.decomposition import coacd_version


def _bench(object_id: str, cache: str, repeats: int, params: CoacdParams) -> dict[str, Any]:
    start = time.perf_counter()
    asset = load_object(object_id, cache_dir=cache, coacd_params=params)
    cold = time.perf_counter() - start
    warm = []
    for _ in range(repeats):
        start = time.perf_counter()
        again = load_object(object_id, cache_dir=cache, coacd_params=params)
        warm.append(time.perf_counter() - start)
        assert again.provenance.get("cache") in ("hit", "none")
    return {
        "object_id": object_id,
        "source": get_entry(object_id).source,
        "triangles": len(asset.faces),
        "hulls": len(asset.hulls),
        "decompose_s": asset.provenance.get("decompose_seconds"),
        "cold_load_s": round(cold, 3),
        "cached_load_ms": round(1000 * statistics.median(warm), 2),
        "resting_poses": len(asset.resting_probabilities),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--set", default="paper", help="object set (default paper)")
    parser.add_argument("--repeats", type=int, default=5, help="cached loads per object")
    parser.add_argument("--json", default=None, help="also write the rows to this JSON file")
    args = parser.parse_args()
    params = CoacdParams()
    rows = []
    with tempfile.TemporaryDirectory(prefix="gtb-bench-objects-") as cache:
        for object_id in object_set(args.set):
            rows.append(_bench(object_id, cache, args.repeats, params))
    print(f"CoACD {coacd_version()}, params {params.to_dict()}")
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}\n"
    )
    print(
        "| object | source | triangles | hulls | CoACD [s] | cold load [s] | cached load [ms] "
        "| resting poses |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        dec = "-" if r["decompose_s"] is None else f"{r['decompose_s']:.1f}"
        print(
            f"| {r['object_id']} | {r['source']} | {r['triangles']} | {r['hulls']} | {dec} | "
            f"{r['cold_load_s']:.2f} | {r['cached_load_ms']:.1f} | {r['resting_poses']} |"
        )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(
                {"params": params.to_dict(), "coacd": coacd_version(), "rows": rows}, fh, indent=1
            )


if __name__ == "__main__":
    main()
