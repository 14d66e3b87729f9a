"""``grasp-type-bench objects`` (list sets and objects) and ``grasp-type-bench download ycb``."""

from __future__ import annotations

import argparse
import json
import os
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``objects`` and ``download`` subcommands."""
    objects = subparsers.add_parser(
        "objects",
        help="list the object sets with source, mass, size and availability",
        description="List the object sets and their objects: source, mass [kg], size [mm] and "
        "whether each is available on this machine.",
    )
    objects.add_argument("--set", dest="set_name", default=None, help="only this set")
    objects.add_argument(
        "--ycb-root", default=None, help="YCB data root (default $GRASP_TYPE_BENCH_YCB)"
    )
    objects.add_argument("--json", action="store_true", help="print JSON instead of a table")
    objects.set_defaults(func=_objects)

    download = subparsers.add_parser(
        "download",
        help="download a dataset into its official layout",
        description="Download dataset archives, verify their SHA-256 and unpack them. Idempotent "
        "and resumable; never prompts.",
    )
    download.add_argument("dataset", choices=["ycb"], help="which dataset")
    download.add_argument(
        "--objects", nargs="+", default=None, help="ids (default: every YCB object of the catalog)"
    )
    download.add_argument(
        "--dest", default=None, help="data root (default $GRASP_TYPE_BENCH_YCB, else ./ycb)"
    )
    download.add_argument(
        "--base-url",
        default=None,
        help="archive base URL (default $GRASP_TYPE_BENCH_YCB_URL or the official bucket)",
    )
    download.add_argument(
        "--checksums", default=None, help="sha256sum-format file of expected archive hashes"
    )
    download.add_argument(
        "--timeout", type=float, default=60.0, help="socket timeout of each connect and read [s]"
    )
    download.add_argument(
        "--deadline",
        type=float,
        default=1800.0,
        help="total time one archive may take, retries included [s]",
    )
    download.set_defaults(func=_download)


def _rows(set_names: list[str], ycb_root: str | None) -> list[dict[str, Any]]:
    import trimesh

    from grasp_type_bench.objects import builtin
    from grasp_type_bench.objects.catalog import DEFAULT_DENSITY, get_entry, object_set
    from grasp_type_bench.objects.datasets import ycb_available
    from grasp_type_bench.paths import ENV_YCB

    root_set = ycb_root is not None or bool(os.environ.get(ENV_YCB))
    rows = []
    for set_name in set_names:
        for object_id in object_set(set_name):
            entry = get_entry(object_id)
            mass, size = entry.mass, entry.size
            if entry.source == "builtin":
                mesh = trimesh.util.concatenate(builtin.build_parts(entry.dataset_name))
                assert isinstance(mesh, trimesh.Trimesh)
                size = (float(mesh.extents[0]), float(mesh.extents[1]), float(mesh.extents[2]))
                mass = mass if mass is not None else float(mesh.volume) * DEFAULT_DENSITY
                available = "yes"
            elif not root_set:
                available = f"no (${ENV_YCB} unset)"
            else:
                available = (
                    "yes" if ycb_available(entry.dataset_name, ycb_root) else "no (not in root)"
                )
            rows.append(
                {
                    "set": set_name,
                    "object_id": object_id,
                    "source": entry.source,
                    "mass_kg": mass,
                    "mass_source": entry.mass_source,
                    "size_m": size,
                    "available": available,
                    "notes": entry.notes,
                }
            )
    return rows


def _objects(args: argparse.Namespace) -> int:
    from grasp_type_bench.objects.catalog import OBJECT_SETS, object_set

    names = list(OBJECT_SETS) if args.set_name is None else [args.set_name]
    for name in names:
        object_set(name)  # raises with the known sets and a did-you-mean
    rows = _rows(names, args.ycb_root)
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    for name in names:
        members = [r for r in rows if r["set"] == name]
        print(f"{name} ({len(members)} objects)")
        print(
            f"  {'object id':<28} {'source':<8} {'mass kg':>8}  {'size mm (x y z)':<18} available"
        )
        for r in members:
            size = " ".join(f"{1000 * s:.0f}" for s in r["size_m"]) if r["size_m"] else "?"
            mass = f"{r['mass_kg']:.4g}" if r["mass_kg"] is not None else "?"
            print(f"  {r['object_id']:<28} {r['source']:<8} {mass:>8}  {size:<18} {r['available']}")
        print()
    return 0


def _read_checksums(path: str) -> dict[str, str]:
    from grasp_type_bench.objects.errors import DownloadError

    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise DownloadError(f"cannot read the checksum file {path!r}: {exc}") from exc
    from grasp_type_bench.objects.download import parse_checksums

    sums = parse_checksums(text)
    if not sums and text.strip():
        raise DownloadError(
            f"checksum file {path!r} holds no '<sha256>  <path>' lines (sha256sum format)"
        )
    return sums


def _download(args: argparse.Namespace) -> int:
    from grasp_type_bench.objects.download import DownloadLimits, download_ycb
    from grasp_type_bench.paths import ENV_YCB

    dest = args.dest or os.environ.get(ENV_YCB) or "ycb"
    sums = _read_checksums(args.checksums) if args.checksums else None
    limits = DownloadLimits(timeout=args.timeout, deadline=args.deadline)
    results = download_ycb(
        args.objects, dest, base_url=args.base_url, checksums=sums, limits=limits
    )
    for r in results:
        check = "verified" if r.verified else "recorded (no published checksum)"
        sha = f"sha256 {r.sha256[:16]}... {check}" if r.sha256 else "already present"
        print(f"{r.object_id:<28} {r.status:<10} {r.kind:<10} {sha}")
    print(
        f"\n{len(results)} objects in {os.path.abspath(dest)}. Use them with:\n"
        f"  export {ENV_YCB}={os.path.abspath(dest)}"
    )
    return 0
