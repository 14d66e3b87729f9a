"""Command line of the learning stage: ``grasp-type-bench train`` (``collect`` joins it later).

Heavy modules are imported inside the handlers so ``grasp-type-bench --help`` stays fast.
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the learning stage's subcommands to the top-level parser."""
    _add_train(subparsers)


def _add_train(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "train",
        help="fit the PCA, type-aware and type-free grasp models and print their evaluation",
        description=(
            "Compose the paper's training set (k successes + 2k failures per grasp type, seeded) "
            "from collected trials, fit the voxel PCA, one classifier + GMM prior per grasp type "
            "and the type-free model, save them as one model file and print the leave-one-out "
            "classifier table next to the paper's numbers."
        ),
    )
    p.add_argument("--data", required=True, help="dataset .npz file or directory of .npz shards")
    p.add_argument("--out", required=True, help="model file to write (.npz)")
    p.add_argument("--k", type=int, default=20, help="successes per type (failures: 2k) [20]")
    p.add_argument(
        "--prior-on",
        choices=("successes", "all"),
        default="successes",
        help="fit the GMM prior on the successes (paper) or on all training grasps (code)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the training-set draw [0]")
    p.set_defaults(func=_train)


def _train(args: argparse.Namespace) -> int:
    from grasp_type_bench.learning.dataset import compose_training_set, load_dataset
    from grasp_type_bench.learning.evaluation import evaluate_classifiers, format_evaluation
    from grasp_type_bench.learning.models import GraspModelConfig
    from grasp_type_bench.learning.serialization import save_models
    from grasp_type_bench.learning.training import train_models

    config = GraspModelConfig(k=args.k, prior_on=args.prior_on, seed=args.seed)
    dataset = load_dataset(args.data)
    models = train_models(dataset, config)
    training_set = compose_training_set(
        dataset, k=config.k, failure_ratio=config.failure_ratio, seed=config.seed
    )
    result = evaluate_classifiers(training_set, config, models.pca)
    path = save_models(models, args.out)
    print(
        f"trained on {len(training_set)} of {len(dataset)} grasps from {args.data} "
        f"(k = {config.k}, prior on {config.prior_on}, seed {config.seed}, "
        f"features from {'voxel PCA' if models.pca is not None else 'stored features'}, "
        f"protocol hash {models.protocol_hash or '(unknown)'!s})"
    )
    print(format_evaluation(result))
    print(f"wrote {path}")
    return 0
