"""Classifier evaluation as in the paper (Sec. V-A): leave-one-out accuracy and F1, and more.

Per type, the type's classifier is cross-validated on that type's training grasps; the type-free
classifier on all of them, and its held-out predictions are also scored on each type's grasps.
The PCA is not refit per fold (the paper fits it once on all training grasps).

Beside the paper's accuracy and F1 every row reports what tells a classifier from a guess: the
ROC-AUC of its held-out success probabilities, the accuracy of always predicting the majority
class (the trivial baseline: 0.67 on the paper's 1:2 sets), and a Wilson 95 % interval of the
accuracy. ``cv="loo"`` is the paper's leave-one-out; ``cv="object"`` a grouped k-fold that holds
out whole objects (no grasp of a test object is seen in training: how the planners are used).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from sklearn.metrics import accuracy_score, f1_score, roc_auc_score
from sklearn.model_selection import GroupKFold, LeaveOneOut, cross_val_predict

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import GraspDataset
from grasp_type_bench.learning.models import GraspModelConfig, make_classifier
from grasp_type_bench.learning.training import GridEncoder, dataset_features

__all__ = [
    "CV_SCHEMES",
    "PAPER_SCORES",
    "ClassifierScores",
    "EvaluationResult",
    "evaluate_classifiers",
    "format_evaluation",
    "heldout_probabilities",
    "loo_predictions",
    "wilson_interval",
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
        auc: ROC-AUC of the held-out success probabilities (nan with one class only).
        baseline: Accuracy of always predicting the majority class.
        accuracy_ci: Wilson 95 % interval of the accuracy.
    """

    accuracy: float
    f1: float
    n: int
    n_successes: int
    auc: float = float("nan")
    baseline: float = float("nan")
    accuracy_ci: tuple[float, float] = (float("nan"), float("nan"))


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


#: Cross-validation schemes of :func:`evaluate_classifiers`.
CV_SCHEMES: tuple[str, ...] = ("loo", "object")
#: Folds of the grouped (``"object"``) scheme (fewer when there are fewer objects).
OBJECT_FOLDS = 5


def loo_predictions(x: np.ndarray, y: np.ndarray, config: GraspModelConfig) -> np.ndarray:
    """(N,) leave-one-out class predictions of the configured classifier on x (N, D), y (N,)."""
    pred: np.ndarray = cross_val_predict(make_classifier(config), x, y, cv=LeaveOneOut())
    return pred


def heldout_probabilities(
    x: np.ndarray,
    y: np.ndarray,
    config: GraspModelConfig,
    groups: np.ndarray | None = None,
) -> np.ndarray:
    """(N,) held-out success probabilities: leave-one-out, or a grouped k-fold over ``groups``
    (e.g. object ids: each fold holds out whole groups)."""
    if groups is None:
        cv: object = LeaveOneOut()
    else:
        cv = list(GroupKFold(n_splits=min(OBJECT_FOLDS, len(set(groups)))).split(x, y, groups))
    proba: np.ndarray = cross_val_predict(
        make_classifier(config),
        x,
        y,
        cv=cv,
        method="predict_proba",
    )
    return np.asarray(proba[:, 1])


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a proportion (95 % by default)."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (float(centre - half), float(centre + half))


def _scores(y: np.ndarray, proba: np.ndarray) -> ClassifierScores:
    pred = (proba >= 0.5).astype(np.int64)
    correct = int(np.sum(pred == y))
    n_succ = int(np.sum(y))
    auc = float(roc_auc_score(y, proba)) if 0 < n_succ < y.size else float("nan")
    return ClassifierScores(
        accuracy=float(accuracy_score(y, pred)),
        f1=float(f1_score(y, pred, zero_division=0)),
        n=int(y.size),
        n_successes=n_succ,
        auc=auc,
        baseline=max(n_succ, y.size - n_succ) / max(1, y.size),
        accuracy_ci=wilson_interval(correct, int(y.size)),
    )


def evaluate_classifiers(
    training_set: GraspDataset,
    config: GraspModelConfig,
    pca: GridEncoder | None = None,
    cv: str = "loo",
) -> EvaluationResult:
    """Held-out scores of every classifier on a composed training set.

    Args:
        training_set: The grasps the models were trained on (e.g. ``compose_training_set``).
        config: The classifier hyper-parameters.
        pca: The models' PCA, to turn grids into features (else the stored features are used).
        cv: ``"loo"`` (the paper's leave-one-out) or ``"object"`` (a grouped k-fold holding
            out whole objects; needs ``extras["object_id"]``).

    Raises:
        ConfigError: Another ``cv``, or ``"object"`` without object ids.
    """
    from grasp_type_bench.errors import ConfigError

    if cv not in CV_SCHEMES:
        raise ConfigError(f"cv {cv!r} unknown; valid: {list(CV_SCHEMES)}")
    groups = None
    if cv == "object":
        if "object_id" not in training_set.extras:
            raise ConfigError("cv='object' needs the training set's extras['object_id']")
        groups = np.asarray(training_set.extras["object_id"])
    feats = dataset_features(training_set, pca)
    x = np.hstack([feats, training_set.theta])
    y = training_set.label.astype(np.int64)
    types = [t for t in GraspType if np.any(training_set.planned_type == int(t))]
    per_type = {}
    for t in types:
        rows = training_set.planned_type == int(t)
        sub = None if groups is None else groups[rows]
        per_type[t] = _scores(y[rows], heldout_probabilities(x[rows], y[rows], config, sub))
    pred_free = heldout_probabilities(x, y, config, groups)
    on_type = {}
    for t in types:
        rows = training_set.planned_type == int(t)
        on_type[t] = _scores(y[rows], pred_free[rows])
    return EvaluationResult(
        per_type=per_type, type_free=_scores(y, pred_free), type_free_on_type=on_type
    )


def _fmt(value: float | None) -> str:
    return "   -" if value is None else f"{value:.2f}"


def format_evaluation(result: EvaluationResult, title: str = "leave-one-out") -> str:
    """The evaluation as a plain-text table, side by side with the paper's numbers (accuracy
    with its Wilson 95 % interval, F1, ROC-AUC, and the trivial baseline's accuracy)."""
    rows: list[tuple[str, ClassifierScores, bool]] = [
        (t.label, s, True) for t, s in result.per_type.items()
    ]
    rows.append(("type-free", result.type_free, True))
    rows += [(f"type-free on {t.label}", s, False) for t, s in result.type_free_on_type.items()]
    head = (
        f"{'classifier (' + title + ')':<28} {'n':>4} {'succ':>5}  "
        f"{'acc':>5} {'95% CI':>11} {'paper':>5}  {'F1':>5} {'paper':>5}  {'AUC':>5} "
        f"{'trivial':>7}"
    )
    lines = [head, "-" * len(head)]
    for name, s, show_f1 in rows:
        paper_acc, paper_f1 = PAPER_SCORES.get(name, (None, None))
        f1 = f"{s.f1:.2f}" if show_f1 else "   -"
        ci = f"[{s.accuracy_ci[0]:.2f}, {s.accuracy_ci[1]:.2f}]"
        lines.append(
            f"{name:<28} {s.n:>4} {s.n_successes:>5}  {s.accuracy:>5.2f} {ci:>11} "
            f"{_fmt(paper_acc):>5}  {f1:>5} {_fmt(paper_f1):>5}  {s.auc:>5.2f} {s.baseline:>7.2f}"
        )
    return "\n".join(lines)
