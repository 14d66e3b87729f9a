"""Write the machine-readable record (``.json``) of a bundled model: collection + model + train log.

A bundled model ``assets/models/NAME.npz`` comes with ``NAME.json``: where the model came from
(the two commands, the collection seed and data protocol, the sampler settings), what the
collection found per grasp type (attempts, successes, attempts to the K-th success, lifts,
failure reasons, attempts and successes per face, successes per object), the training
provenance stored in the model, the source trial of every training row, the text ``train``
printed and the software versions. This script regenerates that file::

    .venv/bin/python tools/model_record.py \\
        --collection DATA/builtin-train \\
        --model assets/models/grasp_model.npz \\
        --train-log train.out \\
        --collect-command "grasp-type-bench collect --objects builtin-train --successes 20 ..." \\
        --train-command "grasp-type-bench train --data DATA/builtin-train --out ... --k 20" \\
        --object-set builtin-train \\
        --out assets/models/grasp_model.json

Where each key comes from:

- ``model``, ``sha256``: the model file's name and the SHA-256 of its bytes.
- ``protocol_hash``, ``collection_seed``, ``trial_seed_rule``, ``heuristic``, ``env_kwargs``,
  ``data_protocol``: the collection manifest ``collection.json`` (the protocol hash must agree
  with the shards' and the model's).
- ``per_type``: every stored trial, the ``unplanned/`` ones (``segmentation_failed``,
  ``reset_failed``) included in ``attempts`` and ``failure_reasons`` (``none`` = success); the
  per-face counts, ``lifts`` and ``successes_by_object`` cover the trials that executed a grasp.
  ``attempts_to_{K}th_success`` counts the trials, in trial-index order, up to and including the
  K-th success (null if the type has fewer); K is ``--successes``, else the ``--successes`` of
  the collect command, else each type's number of successes.
- ``training``: the model's stored training metadata without ``source_index``;
  ``training_source_trials``: for each ``source_index`` (a row of ``load_dataset(collection)``),
  that trial's type code, trial index, success and object id, in training-row order.
- ``train_output``: the lines of the train log, as printed.
- ``versions``: the installed packages and the Python running this script (run it in the
  environment that trained the model).

The output is ``json.dumps(record, indent=1)`` plus a newline, the bundled records' format.
"""

from __future__ import annotations

import argparse
import json
import platform
import shlex
import sys
from collections import Counter
from collections.abc import Iterable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.collection_store import (
    MANIFEST_NAME,
    MANIFEST_SCHEMA,
    read_manifest,
    stored_trials,
)
from grasp_type_bench.learning.dataset import GraspDataset, load_dataset
from grasp_type_bench.learning.errors import LearningError
from grasp_type_bench.learning.serialization import load_models
from grasp_type_bench.objects.cache import file_sha256

#: Distributions whose versions the record lists (plus ``python``).
VERSION_PACKAGES: tuple[str, ...] = ("grasp_type_bench", "mujoco", "numpy", "scikit-learn", "scipy")


class RecordError(Exception):
    """An input is missing or does not fit the others (the message names the path)."""


# ------------------------------------------------------------------------------------ inputs
def checked_manifest(collection: Path) -> dict[str, Any]:
    """The collection manifest of ``collection``."""
    if not collection.is_dir():
        raise RecordError(f"collection directory {collection} does not exist")
    path = collection / MANIFEST_NAME
    try:
        manifest = read_manifest(collection)
    except json.JSONDecodeError as exc:
        raise RecordError(f"{path} is not valid JSON: {exc}") from None
    if manifest is None:
        raise RecordError(f"{collection} is not a collection directory (no {MANIFEST_NAME})")
    if manifest.get("schema") != MANIFEST_SCHEMA:
        raise RecordError(
            f"{path} is not a collection manifest (schema {manifest.get('schema')!r}, "
            f"expected {MANIFEST_SCHEMA!r})"
        )
    missing = [
        k
        for k in ("protocol_hash", "protocol", "seed", "heuristic", "env_kwargs", "seed_rule")
        if k not in manifest
    ]
    if missing:
        raise RecordError(f"{path} lacks the manifest entries {', '.join(missing)}")
    return manifest


def read_train_log(path: Path) -> list[str]:
    """The lines ``grasp-type-bench train`` printed (trailing blank lines dropped)."""
    if not path.is_file():
        raise RecordError(f"train log {path} does not exist")
    lines = path.read_text().splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise RecordError(f"train log {path} is empty")
    return lines


def command_option(command: str, option: str) -> str | None:
    """The value of ``option`` (``--name VALUE`` or ``--name=VALUE``) in a shell command line."""
    tokens = shlex.split(command)
    for i, token in enumerate(tokens):
        if token == option and i + 1 < len(tokens):
            return tokens[i + 1]
        if token.startswith(option + "="):
            return token[len(option) + 1 :]
    return None


def target_successes(explicit: int | None, collect_command: str) -> int | None:
    """K of ``attempts_to_{K}th_success``: ``--successes`` here, else the collect command's."""
    if explicit is not None:
        return explicit
    value = command_option(collect_command, "--successes")
    if value is None:
        return None
    try:
        return int(value)
    except ValueError:
        raise RecordError(f"--collect-command has a non-integer --successes {value!r}") from None


def installed_versions(packages: Iterable[str] = VERSION_PACKAGES) -> dict[str, str]:
    """Installed versions of ``packages`` and of the running Python."""
    versions = {}
    for name in packages:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            raise RecordError(f"package {name!r} is not installed in {sys.prefix}") from None
    versions["python"] = platform.python_version()
    return versions


# ---------------------------------------------------------------------------------- per type
def _sorted_counts(values: Iterable[str]) -> dict[str, int]:
    return dict(sorted(Counter(values).items()))


def attempts_to_kth(trials: Sequence[dict[str, Any]], k: int) -> int | None:
    """Trials, in index order, up to and including the ``k``-th success (None if fewer)."""
    successes = 0
    for n, row in enumerate(sorted(trials, key=lambda r: r["index"]), start=1):
        successes += bool(row["success"])
        if successes == k:
            return n
    return None


def per_type_stats(
    trials: Sequence[dict[str, Any]], dataset: GraspDataset, k: int | None
) -> dict[str, dict[str, Any]]:
    """The ``per_type`` block: one entry per grasp type with stored trials, in type order.

    Args:
        trials: Light records of every stored trial (planned and unplanned), see
            :func:`~grasp_type_bench.learning.collection_store.stored_trials`.
        dataset: The trials that executed a grasp (``load_dataset(collection)``).
        k: Success target (None: each type's number of successes).
    """
    face = dataset.extras["face"].astype(str)
    object_id = dataset.extras["object_id"].astype(str)
    lift = dataset.extras["lift_success"].astype(bool)
    out: dict[str, dict[str, Any]] = {}
    for t in GraspType:
        mine = [r for r in trials if r["grasp_type"] == int(t)]
        if not mine:
            continue
        rows = dataset.planned_type == int(t)
        won = rows & dataset.label
        n_success = sum(bool(r["success"]) for r in mine)
        target = n_success if k is None else k
        out[t.label] = {
            "attempts": len(mine),
            "successes": n_success,
            f"attempts_to_{target}th_success": attempts_to_kth(mine, target),
            "lifts": int(np.sum(lift[rows])),
            "failure_reasons": _sorted_counts(r["failure_reason"] for r in mine),
            "attempts_by_face": _sorted_counts(face[rows].tolist()),
            "successes_by_face": _sorted_counts(face[won].tolist()),
            "successes_by_object": _sorted_counts(object_id[won].tolist()),
        }
    return out


def check_trials(collection: Path, trials: Sequence[dict[str, Any]], dataset: GraspDataset) -> None:
    """The light records and the dataset rows describe the same trials, each stored once."""
    keys = [(r["grasp_type"], r["index"]) for r in trials]
    dup = [key for key, n in Counter(keys).items() if n > 1]
    if dup:
        raise RecordError(f"{collection} stores trials more than once, e.g. (type, index) {dup[0]}")
    planned = set(
        zip(dataset.planned_type.tolist(), dataset.extras["trial_index"].tolist(), strict=True)
    )
    if len(planned) != len(dataset) or not planned <= set(keys):
        raise RecordError(f"{collection}: the dataset rows do not match the stored trial records")


# ---------------------------------------------------------------------------------- training
def training_blocks(
    model_path: Path, model_meta: dict[str, Any], dataset: GraspDataset, collection: Path
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``training`` (the model's metadata less ``source_index``) and ``training_source_trials``."""
    if "source_index" not in model_meta:
        raise RecordError(f"model {model_path} stores no source_index in its metadata")
    n_source = model_meta.get("n_source_rows")
    if n_source is not None and int(n_source) != len(dataset):
        raise RecordError(
            f"model {model_path} was trained on {n_source} rows, but {collection} holds "
            f"{len(dataset)}: not this model's collection (or it grew since)"
        )
    source = [int(i) for i in model_meta["source_index"]]
    bad = [i for i in source if not 0 <= i < len(dataset)]
    if bad:
        raise RecordError(
            f"model {model_path} names source rows {bad[:5]} outside the {len(dataset)} rows "
            f"of {collection}"
        )
    training = {k: v for k, v in model_meta.items() if k != "source_index"}
    index = dataset.extras["trial_index"]
    object_id = dataset.extras["object_id"]
    trials = [
        {
            "type": int(dataset.planned_type[i]),
            "index": int(index[i]),
            "success": bool(dataset.label[i]),
            "object_id": str(object_id[i]),
        }
        for i in source
    ]
    return training, trials


# ------------------------------------------------------------------------------------ record
def build_record(
    collection: Path,
    model_path: Path,
    train_log: Path,
    collect_command: str,
    train_command: str,
    object_set: str,
    successes: int | None = None,
) -> dict[str, Any]:
    """The model record (key order as in the bundled ``.json`` files)."""
    manifest = checked_manifest(collection)
    phash = str(manifest["protocol_hash"])
    try:
        dataset = load_dataset(collection)
        trials = stored_trials(collection)
    except (LearningError, OSError, KeyError, ValueError) as exc:
        raise RecordError(f"cannot read the shards of {collection}: {exc}") from None
    missing = {"face", "object_id", "lift_success", "trial_index"} - set(dataset.extras)
    if missing:
        raise RecordError(f"the shards of {collection} lack the arrays {sorted(missing)}")
    if dataset.protocol_hash != phash:
        raise RecordError(
            f"the shards of {collection} carry protocol hash {dataset.protocol_hash!r}, its "
            f"{MANIFEST_NAME} {phash!r}"
        )
    check_trials(collection, trials, dataset)
    try:
        models = load_models(model_path)
    except (LearningError, OSError) as exc:
        raise RecordError(str(exc)) from None
    if models.protocol_hash != phash:
        raise RecordError(
            f"model {model_path} was trained under protocol hash {models.protocol_hash!r}, "
            f"but {collection} was collected under {phash!r}"
        )
    training, source_trials = training_blocks(
        model_path, dict(models.metadata), dataset, collection
    )
    k = target_successes(successes, collect_command)
    if k is not None and k < 1:
        raise RecordError(f"the success target must be a positive integer, got {k}")
    return {
        "model": model_path.name,
        "sha256": file_sha256(model_path),
        "protocol_hash": phash,
        "object_set": object_set,
        "collect_command": collect_command,
        "train_command": train_command,
        "collection_seed": manifest["seed"],
        "trial_seed_rule": manifest["seed_rule"],
        "heuristic": manifest["heuristic"],
        "env_kwargs": manifest["env_kwargs"],
        "data_protocol": manifest["protocol"],
        "per_type": per_type_stats(trials, dataset, k),
        "training": training,
        "training_source_trials": source_trials,
        "train_output": read_train_log(train_log),
        "versions": installed_versions(),
    }


def write_record(record: dict[str, Any], path: Path) -> None:
    """Write ``record`` as the bundled records are formatted (indent 1, trailing newline)."""
    if not path.parent.is_dir():
        raise RecordError(f"output directory {path.parent} does not exist")
    path.write_text(json.dumps(record, indent=1) + "\n")


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="model_record.py",
        description="Write the machine-readable record (.json) of a trained grasp model from its "
        "collection directory, model file and train log.",
    )
    p.add_argument(
        "--collection",
        required=True,
        type=Path,
        help="collection directory (grasp-type-bench collect --out)",
    )
    p.add_argument("--model", required=True, type=Path, help="trained model file (.npz)")
    p.add_argument(
        "--train-log",
        required=True,
        type=Path,
        help="file holding what grasp-type-bench train printed",
    )
    p.add_argument("--collect-command", required=True, help="the collect command line, verbatim")
    p.add_argument("--train-command", required=True, help="the train command line, verbatim")
    p.add_argument("--object-set", required=True, help="object set name (e.g. builtin-train)")
    p.add_argument(
        "--successes",
        type=int,
        default=None,
        help="K of attempts_to_{K}th_success [the --successes of --collect-command]",
    )
    p.add_argument("--out", required=True, type=Path, help="record file to write (.json)")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        record = build_record(
            collection=args.collection,
            model_path=args.model,
            train_log=args.train_log,
            collect_command=args.collect_command,
            train_command=args.train_command,
            object_set=args.object_set,
            successes=args.successes,
        )
        write_record(record, args.out)
    except RecordError as exc:
        print(f"model_record.py: error: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
