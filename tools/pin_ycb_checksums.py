"""Pin the SHA-256 of the official YCB archives in the package (needs network access).

Writes ``grasp_type_bench/assets/datasets/ycb_checksums.json``: for every YCB object of the catalog
(or those given), the archive the downloader would use is fetched from the official bucket into a
temporary folder and hashed. Only hashes measured this way (or taken from a download manifest
whose URLs are the official bucket's, ``--from-manifest``) are written; nothing is guessed.

    .venv/bin/python tools/pin_ycb_checksums.py                    # every catalog object
    .venv/bin/python tools/pin_ycb_checksums.py --objects 006_mustard_bottle
    .venv/bin/python tools/pin_ycb_checksums.py --from-manifest /data/ycb/.downloads/manifest.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

from grasp_type_bench import paths
from grasp_type_bench.objects.download import (
    _KINDS,
    LEGACY_BASE_URL,
    OFFICIAL_BASE_URL,
    DownloadLimits,
    default_ycb_objects,
)
from grasp_type_bench.objects.http_get import NotFound, fetch_to_file

PIN_FILE = paths.asset_path("datasets", "ycb_checksums.json")


def _measure(object_id: str, limits: DownloadLimits, tmp: Path) -> tuple[str, str] | None:
    for kind in ("google_16k", "berkeley"):
        rel = _KINDS[kind][0].format(id=object_id)
        part = tmp / Path(rel).name
        try:
            budget = limits.budget(limits.max_archive_bytes, limits.retries)
            fetch_to_file(f"{OFFICIAL_BASE_URL}/{rel}", part, budget, limits.deadline)
        except NotFound:
            continue
        digest = hashlib.sha256(part.read_bytes()).hexdigest()
        part.unlink()
        return rel, digest
    return None


def _from_manifest(path: Path) -> dict[str, str]:
    pins = {}
    for entry in json.loads(path.read_text()).values():
        url = str(entry.get("url", ""))
        for base in (OFFICIAL_BASE_URL, LEGACY_BASE_URL):
            if url.startswith(base + "/"):
                pins[url[len(base) + 1 :]] = str(entry["sha256"])
    return pins


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", nargs="+", default=None)
    parser.add_argument("--from-manifest", type=Path, default=None)
    args = parser.parse_args()
    data = json.loads(PIN_FILE.read_text())
    pins: dict[str, str] = dict(data["sha256"])
    if args.from_manifest is not None:
        pins.update(_from_manifest(args.from_manifest))
    else:
        limits = DownloadLimits()
        with tempfile.TemporaryDirectory() as tmp:
            for object_id in args.objects or default_ycb_objects():
                found = _measure(object_id, limits, Path(tmp))
                if found is None:
                    print(f"{object_id}: no official archive", file=sys.stderr)
                    continue
                pins[found[0]] = found[1]
                print(f"{found[1]}  {found[0]}")
    data["sha256"] = dict(sorted(pins.items()))
    PIN_FILE.write_text(json.dumps(data, indent=1) + "\n")
    print(f"{len(pins)} archives pinned in {PIN_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
