"""On-disk layout of a collection directory: dataset shards, unplanned trials, the manifest.

Every file is written to a temporary name and then ``os.replace``-d, so a run killed at any
moment leaves only whole files (see :mod:`grasp_type_bench.learning.collection`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from grasp_type_bench._atomic import atomic_file, is_temp_file, write_text_atomic
from grasp_type_bench.learning.dataset import GraspDataset, note_trials
from grasp_type_bench.learning.errors import DatasetError

__all__ = [
    "MANIFEST_NAME",
    "MANIFEST_SCHEMA",
    "MANIFEST_SCHEMA_VERSION",
    "UNPLANNED_DIR",
    "UNPLANNED_SCHEMA",
    "UNPLANNED_SCHEMA_VERSION",
    "check_manifest",
    "read_manifest",
    "stored_trials",
    "write_rows",
]

MANIFEST_NAME = "collection.json"
MANIFEST_SCHEMA = "grasp_type_bench.collection"
MANIFEST_SCHEMA_VERSION = 1
UNPLANNED_SCHEMA = "grasp_type_bench.unplanned_trials"
UNPLANNED_SCHEMA_VERSION = 1
UNPLANNED_DIR = "unplanned"


def _atomic_savez(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    with atomic_file(path) as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]


def _next_shard(directory: Path) -> int:
    names = [p.name for p in directory.glob("shard-*.npz") if not is_temp_file(p)]
    return 1 + max((int(n[6:12]) for n in names), default=-1)


def read_manifest(out_dir: str | Path) -> dict[str, Any] | None:
    """The manifest of a collection directory, or None when it has none."""
    path = Path(out_dir) / MANIFEST_NAME
    if not path.is_file():
        return None
    manifest: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    return manifest


def check_manifest(out_dir: Path, manifest: dict[str, Any]) -> None:
    path = out_dir / MANIFEST_NAME
    if not path.is_file():
        if any(out_dir.glob("shard-*.npz")):
            raise DatasetError(f"{out_dir} holds shards but no {MANIFEST_NAME}; not resumable")
        out_dir.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        return
    stored = json.loads(path.read_text())
    diffs = [k for k in manifest if stored.get(k) != manifest[k]]
    if diffs:
        raise DatasetError(
            f"{out_dir} was collected with other settings ({', '.join(diffs)} differ); "
            f"resume with the same settings or collect into another directory"
        )


def stored_trials(out_dir: str | Path) -> list[dict[str, Any]]:
    """Light records (type, index, success, planned, failure reason) of every trial stored in
    ``out_dir``.

    Raises:
        DatasetError: A trial is stored twice.
    """
    out_dir = Path(out_dir)
    rows: list[dict[str, Any]] = []
    seen: dict[tuple[int, int], Path] = {}
    for directory in (out_dir, out_dir / UNPLANNED_DIR):
        for path in sorted(directory.glob("shard-*.npz")):
            if is_temp_file(path):
                continue
            with np.load(path, allow_pickle=False) as data:
                success = data.get("label", None)
                types = data["planned_type"]
                index = data["extra/trial_index"]
                reasons = data["extra/failure_reason"]
                note_trials(seen, types, index, path)
                for j in range(len(types)):
                    rows.append(
                        {
                            "grasp_type": int(types[j]),
                            "index": int(index[j]),
                            "success": bool(success[j]) if success is not None else False,
                            "planned": success is not None,
                            "failure_reason": str(reasons[j]),
                        }
                    )
    return rows


def write_rows(
    out_dir: Path,
    rows: list[dict[str, Any]],
    protocol_hash: str,
    execution_protocol: Mapping[str, Any] | None = None,
) -> None:
    """Append finished trials as shards: a grasp dataset of the planned trials (carrying the
    execution protocol, so models trained on it know their env) and, for trials that never
    reached a grasp, an ``unplanned/`` shard."""
    rows = sorted(rows, key=lambda r: (r["grasp_type"], r["index"]))
    planned = [r for r in rows if r["planned"]]
    unplanned = [r for r in rows if not r["planned"]]
    common = ("object_id", "object_pose", "resting_index", "spawn_xy", "spawn_yaw")

    def extras(rs: list[dict[str, Any]]) -> dict[str, np.ndarray]:
        out = {
            "trial_index": np.array([r["index"] for r in rs], dtype=np.int64),
            "seed": np.array([r["seed"] for r in rs], dtype=np.uint64),
            "failure_reason": np.array([r["failure_reason"] for r in rs], dtype="<U32"),
        }
        for name in common:
            out[name] = np.array([r[name] for r in rs])
        out["object_id"] = out["object_id"].astype("<U128")
        return out

    if planned:
        ex = extras(planned)
        ex["lift_success"] = np.array([r["lift_success"] for r in planned], dtype=np.bool_)
        ex["type_match"] = np.array([r["type_match"] for r in planned], dtype=np.bool_)
        ex["face"] = np.array([r["face"] for r in planned], dtype="<U16")
        dataset = GraspDataset(
            theta=np.stack([r["theta"] for r in planned]),
            planned_type=np.array([r["grasp_type"] for r in planned], dtype=np.int64),
            executed_type=np.array([r["executed_type"] for r in planned], dtype=np.int64),
            label=np.array([r["success"] for r in planned], dtype=np.bool_),
            grids=np.stack([r["grid"] for r in planned]),
            protocol_hash=protocol_hash,
            extras=ex,
            execution_protocol=execution_protocol,
        )
        dataset.save(out_dir / f"shard-{_next_shard(out_dir):06d}.npz")
    if unplanned:
        directory = out_dir / UNPLANNED_DIR
        arrays = {
            "schema": np.array(UNPLANNED_SCHEMA),
            "schema_version": np.array(UNPLANNED_SCHEMA_VERSION),
            "protocol_hash": np.array(protocol_hash),
            "planned_type": np.array([r["grasp_type"] for r in unplanned], dtype=np.int64),
            **{f"extra/{k}": v for k, v in extras(unplanned).items()},
        }
        _atomic_savez(directory / f"shard-{_next_shard(directory):06d}.npz", arrays)
