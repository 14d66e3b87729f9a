"""Classifier evaluation as in the paper (Sec. V-A): leave-one-out accuracy and F1.

Per type, the type's classifier is cross-validated on that type's training grasps; the type-free
classifier on all of them, and its leave-one-out predictions are also scored on each type's
grasps. The PCA is not refit per fold (the paper fits it once on all training grasps).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from sklearn.metrics import accuracy_score, f1_score
from sklearn.model_selection import LeaveOneOut, cross_val_predict

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import GraspDataset
from grasp_type_bench.learning.models import GraspModelConfig, make_classifier
from grasp_type_bench.learning.training import GridEncoder, dataset_features

__all__ = [
    "PAPER_SCORES",
    "ClassifierScores",
    "EvaluationResult",
    "evaluate_classifiers",
    "format_evaluation",
    "loo_predictions",
]

#: Paper Sec. V-A, leave-one-out on 120 samples: (accuracy, F1) per row, None where not reported.
PAPER_SCORES: dict[str, tuple[float, float | None]] = {
    "precision": (0.85, 0.78),
    "power": (0.87, 0.81),
    "type-free": (0.82, 0.74),
    "type-free on precision": (0.80, None),
    "type-free on power": (0.83, None),
}


@dataclass(frozen=True)
class ClassifierScores:
    """Leave-one-out scores of one classifier on one set of grasps.

    Attributes:
        accuracy: Fraction of correct predictions.
        f1: F1 of the success class (0 when no success is predicted or present).
        n: Number of grasps.
        n_successes: Successes among them.
    """

    accuracy: float
    f1: float
    n: int
    n_successes: int


@dataclass(frozen=True, eq=False)
class EvaluationResult:
    """The paper's classifier table.

    Attributes:
        per_type: Each type's classifier on its own grasps.
        type_free: The type-free classifier on all grasps.
        type_free_on_type: The type-free classifier's leave-one-out predictions scored on each
            type's grasps.
    """

    per_type: Mapping[GraspType, ClassifierScores]
    type_free: ClassifierScores
    type_free_on_type: Mapping[GraspType, ClassifierScores]


def loo_predictions(x: np.ndarray, y: np.ndarray, config: GraspModelConfig) -> np.ndarray:
    """(N,) leave-one-out class predictions of the configured classifier on x (N, D), y (N,)."""
    pred: np.ndarray = cross_val_predict(make_classifier(config), x, y, cv=LeaveOneOut())
    return pred


def _scores(y: np.ndarray, pred: np.ndarray) -> ClassifierScores:
    return ClassifierScores(
        accuracy=float(accuracy_score(y, pred)),
        f1=float(f1_score(y, pred, zero_division=0)),
        n=int(y.size),
        n_successes=int(np.sum(y)),
    )


def evaluate_classifiers(
    training_set: GraspDataset, config: GraspModelConfig, pca: GridEncoder | None = None
) -> EvaluationResult:
    """Leave-one-out scores of every classifier on a composed training set.

    Args:
        training_set: The grasps the models were trained on (e.g. ``compose_training_set``).
        config: The classifier hyper-parameters.
        pca: The models' PCA, to turn grids into features (else the stored features are used).
    """
    feats = dataset_features(training_set, pca)
    x = np.hstack([feats, training_set.theta])
    y = training_set.label.astype(np.int64)
    types = [t for t in GraspType if np.any(training_set.planned_type == int(t))]
    per_type = {}
    for t in types:
        rows = training_set.planned_type == int(t)
        per_type[t] = _scores(y[rows], loo_predictions(x[rows], y[rows], config))
    pred_free = loo_predictions(x, y, config)
    on_type = {}
    for t in types:
        rows = training_set.planned_type == int(t)
        on_type[t] = _scores(y[rows], pred_free[rows])
    return EvaluationResult(
        per_type=per_type, type_free=_scores(y, pred_free), type_free_on_type=on_type
    )


def _fmt(value: float | None) -> str:
    return "   -" if value is None else f"{value:.2f}"


def format_evaluation(result: EvaluationResult) -> str:
    """The evaluation as a plain-text table, side by side with the paper's numbers."""
    rows: list[tuple[str, ClassifierScores, bool]] = [
        (t.label, s, True) for t, s in result.per_type.items()
    ]
    rows.append(("type-free", result.type_free, True))
    rows += [(f"type-free on {t.label}", s, False) for t, s in result.type_free_on_type.items()]
    head = (
        f"{'classifier (leave-one-out)':<28} {'n':>4} {'succ':>5}  "
        f"{'acc':>5} {'paper':>5}  {'F1':>5} {'paper':>5}"
    )
    lines = [head, "-" * len(head)]
    for name, s, show_f1 in rows:
        paper_acc, paper_f1 = PAPER_SCORES.get(name, (None, None))
        f1 = f"{s.f1:.2f}" if show_f1 else "   -"
        lines.append(
            f"{name:<28} {s.n:>4} {s.n_successes:>5}  {s.accuracy:>5.2f} {_fmt(paper_acc):>5}  "
            f"{f1:>5} {_fmt(paper_f1):>5}"
        )
    return "\n".join(lines)
