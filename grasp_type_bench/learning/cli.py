"""Command line of the learning stage: ``grasp-type-bench collect`` and ``grasp-type-bench train``.

Heavy modules are imported inside the handlers so ``grasp-type-bench --help`` stays fast.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the learning stage's subcommands to the top-level parser."""
    _add_collect(subparsers)
    _add_train(subparsers)


def _add_collect(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "collect",
        help="collect grasp trials with the noisy heuristic in GraspType-v0 (resumable)",
        description=(
            "Run the heuristic sampler with noise on training objects (spawn region 'train'), one "
            "sampled grasp per trial, and store every trial in npz shards under --out. Trial i of "
            "a type depends only on (--seed, type, i), so a parallel run stores the same rows as "
            "a serial one, and rerunning the same command resumes an interrupted run."
        ),
    )
    p.add_argument(
        "--objects",
        default="builtin-train",
        help="object set name (builtin-train, ycb-train, ...) or comma-separated object ids",
    )
    p.add_argument("--type", choices=("precision", "power", "both"), default="both")
    p.add_argument("--trials", type=int, default=5000, help="trial budget per type [5000]")
    p.add_argument("--out", required=True, help="collection directory (created or resumed)")
    p.add_argument(
        "--successes",
        type=int,
        default=200,
        help="stop each type at its K-th success (and --failures failed grasps) [200: train's "
        "default k; 0 runs the whole --trials budget]",
    )
    p.add_argument(
        "--failures",
        type=int,
        default=200,
        help="failed grasps each type must also have before it stops [200: train's k failures "
        "per k successes; the paper's sets had 2k]",
    )
    p.add_argument("--workers", type=int, default=1, help="worker processes [1]")
    p.add_argument("--seed", type=int, default=0, help="collection seed [0]")
    p.add_argument("--shard-size", type=int, default=100, help="rows per shard file [100]")
    p.add_argument(
        "--heuristic",
        default=None,
        help="JSON object of heuristic sampler options replacing the collection defaults "
        "(see docs/learning.md), e.g. '{\"thumb_j0\": 0.6}'",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_collect)


def _collect(args: argparse.Namespace) -> int:
    import json
    import sys

    from grasp_type_bench import preflight

    # Every check before any work: a typo stops the command here, with no --out directory.
    heuristic_given = preflight.parse_json_object(args.heuristic, "--heuristic")
    ids = preflight.parse_object_ids(args.objects)
    if heuristic_given is not None:
        preflight.check_planners(["heuristic"], {"heuristic": heuristic_given})
    preflight.check_objects_available(ids)

    from tqdm import tqdm

    from grasp_type_bench.learning.collection import (
        COLLECTION_HEURISTIC,
        CollectionConfig,
        collect,
        collection_types,
        summary_lines,
    )

    heuristic = dict(COLLECTION_HEURISTIC) if heuristic_given is None else heuristic_given
    types = collection_types(args.type)
    successes = args.successes or None
    config = CollectionConfig(
        object_ids=ids,
        grasp_types=types,
        trials=args.trials,
        successes=successes,
        failures=(args.failures or None) if successes else None,
        seed=args.seed,
        workers=args.workers,
        shard_size=args.shard_size,
        heuristic=heuristic,
    )
    print(
        f"collecting {'/'.join(t.label for t in types)} on {len(ids)} objects ({args.objects}), "
        f"budget {args.trials} trials per type"
        + (
            f", stop at {args.successes} successes and {args.failures} failures"
            if args.successes
            else ""
        )
        + f", seed {args.seed}, {args.workers} worker(s), heuristic {json.dumps(heuristic)}",
        file=sys.stderr,
    )
    bar = tqdm(
        total=args.trials * len(types),
        unit="trial",
        file=sys.stderr,
        disable=args.no_progress,
        dynamic_ncols=True,
    )

    def progress(per_type: dict[str, Any], new: int) -> None:
        # Trials already stored (a resumed run) count as done.
        bar.update(sum(p.attempts for p in per_type.values()) - bar.n)
        bar.set_postfix_str(
            ", ".join(
                f"{label} {p.successes}/{p.attempts} ({100 * p.success_rate:.1f} %)"
                for label, p in per_type.items()
            ),
            refresh=False,
        )

    try:
        summary = collect(config, args.out, progress=progress)
    finally:
        bar.close()
    print(f"ran {summary.new_trials} new trials")
    for line in summary_lines(summary, types):
        print(line)
    return 0


def _add_train(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "train",
        help="fit the PCA, type-aware and type-free grasp models and print their evaluation",
        description=(
            "Compose the training set (k successes + failure-ratio x k failures per grasp type, "
            "seeded; the paper's set: k = 20, ratio 2) from collected trials, fit the voxel PCA, "
            "one classifier + GMM prior per grasp type and the type-free model, save them as one "
            "model file and print "
            "the held-out classifier tables (accuracy with its 95 % interval, F1, ROC-AUC, the "
            "trivial baseline) next to the paper's numbers."
        ),
    )
    p.add_argument("--data", required=True, help="dataset .npz file or directory of .npz shards")
    p.add_argument("--out", required=True, help="model file to write (.npz)")
    p.add_argument(
        "--k",
        type=int,
        default=200,
        help="successes per type [200; the paper's real-robot budget was 20]",
    )
    p.add_argument(
        "--cv",
        choices=("loo", "object", "both"),
        default="both",
        help="held-out evaluation: the paper's leave-one-out, a k-fold holding out whole "
        "objects, or both [both]",
    )
    p.add_argument(
        "--failure-ratio",
        type=int,
        default=1,
        help="failures per success in the training set [1: balanced; the paper's was 2]",
    )
    p.add_argument(
        "--prior-on",
        choices=("successes", "all"),
        default="successes",
        help="fit the GMM prior on the successes (paper) or on all training grasps (code)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the training-set draw [0]")
    p.set_defaults(func=_train)


def _execution_protocol_of(data: str) -> dict[str, Any] | None:
    """The execution part of a collection directory's data protocol (None: no manifest), for
    collections whose shards predate the execution protocol in the dataset file."""
    from grasp_type_bench.learning.collection_store import read_manifest
    from grasp_type_bench.learning.collection_worker import without_spawn_region

    manifest = read_manifest(data)
    if not manifest or not manifest.get("protocol"):
        return None
    return without_spawn_region(manifest["protocol"])


def _train(args: argparse.Namespace) -> int:
    from pathlib import Path

    from grasp_type_bench.errors import ConfigError

    # Checks before the (slow) imports and the training.
    if not Path(args.data).exists():
        raise ConfigError(
            f"--data {args.data!r} does not exist: give a dataset .npz file or a collection "
            "directory (`grasp-type-bench collect --out DIR`)"
        )
    if args.k < 1:
        raise ConfigError(f"--k must be >= 1 (successes per grasp type), got {args.k}")

    from grasp_type_bench.learning.dataset import compose_training_set, load_dataset
    from grasp_type_bench.learning.evaluation import evaluate_classifiers, format_evaluation
    from grasp_type_bench.learning.models import GraspModelConfig
    from grasp_type_bench.learning.serialization import save_models
    from grasp_type_bench.learning.training import train_models

    config = GraspModelConfig(
        k=args.k, failure_ratio=args.failure_ratio, prior_on=args.prior_on, seed=args.seed
    )
    dataset = load_dataset(args.data)
    models = train_models(dataset, config)  # carries the data's execution protocol, if any
    executed_under = _execution_protocol_of(args.data)
    if "execution_protocol" not in models.metadata and executed_under is not None:
        models = dataclasses.replace(
            models, metadata={**models.metadata, "execution_protocol": executed_under}
        )
    training_set = compose_training_set(
        dataset, k=config.k, failure_ratio=config.failure_ratio, seed=config.seed
    )
    path = save_models(models, args.out)
    print(
        f"trained on {len(training_set)} of {len(dataset)} grasps from {args.data} "
        f"(k = {config.k}, failure ratio {config.failure_ratio}, prior on {config.prior_on}, "
        f"seed {config.seed}, "
        f"features from {'voxel PCA' if models.pca is not None else 'stored features'}, "
        f"protocol hash {models.protocol_hash or '(unknown)'!s})"
    )
    schemes = ("loo", "object") if args.cv == "both" else (args.cv,)
    titles = {"loo": "leave-one-out", "object": "held-out objects"}
    for scheme in schemes:
        result = evaluate_classifiers(training_set, config, models.pca, cv=scheme)
        print(format_evaluation(result, titles[scheme]))
    print(f"wrote {path}")
    return 0
