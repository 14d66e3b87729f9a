"""Leave-one-out classifier evaluation and the paper table."""

from __future__ import annotations

import numpy as np
from learning_synth import synthetic_dataset
from sklearn.linear_model import LogisticRegression

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import compose_training_set
from grasp_type_bench.learning.evaluation import evaluate_classifiers, format_evaluation
from grasp_type_bench.learning.models import GraspModelConfig


def hand_rolled_loo(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    pred = np.empty_like(y)
    for i in range(y.size):
        keep = np.arange(y.size) != i
        clf = LogisticRegression(C=1.0, max_iter=1000).fit(x[keep], y[keep])
        pred[i] = clf.predict(x[i : i + 1])[0]
    return pred


def scores(y: np.ndarray, pred: np.ndarray) -> tuple[float, float]:
    tp = np.sum((pred == 1) & (y == 1))
    fp = np.sum((pred == 1) & (y == 0))
    fn = np.sum((pred == 0) & (y == 1))
    f1 = 2 * tp / (2 * tp + fp + fn) if tp else 0.0
    return float(np.mean(pred == y)), float(f1)


def test_loo_matches_a_hand_rolled_loop() -> None:
    config = GraspModelConfig(k=4)
    train = compose_training_set(synthetic_dataset(n_per_type=40, seed=8), k=4)
    result = evaluate_classifiers(train, config)
    x = np.hstack([train.features, train.theta])
    y = train.label.astype(np.int64)
    free = hand_rolled_loo(x, y)
    assert (result.type_free.accuracy, result.type_free.f1) == scores(y, free)
    assert result.type_free.n == 24 and result.type_free.n_successes == 8
    for t in GraspType:
        rows = train.planned_type == int(t)
        own = hand_rolled_loo(x[rows], y[rows])
        assert (result.per_type[t].accuracy, result.per_type[t].f1) == scores(y[rows], own)
        assert result.type_free_on_type[t].accuracy == scores(y[rows], free[rows])[0]


def test_table_shows_ours_next_to_the_paper() -> None:
    train = compose_training_set(synthetic_dataset(seed=9), k=20)
    result = evaluate_classifiers(train, GraspModelConfig())
    table = format_evaluation(result).splitlines()
    assert table[0].split() == [
        "classifier",
        "(leave-one-out)",
        "n",
        "succ",
        "acc",
        "95%",
        "CI",
        "paper",
        "F1",
        "paper",
        "AUC",
        "trivial",
    ]
    # n, succ, acc, the CI's two ends, the paper's acc, F1, the paper's F1, AUC, trivial
    rows = {" ".join(line.split()[:-10]): line.split()[-10:] for line in table[2:]}
    p = result.per_type[GraspType.PRECISION]
    low, high = p.accuracy_ci
    assert rows["precision"] == [
        "60",
        "20",
        f"{p.accuracy:.2f}",
        f"[{low:.2f},",
        f"{high:.2f}]",
        "0.85",
        f"{p.f1:.2f}",
        "0.78",
        f"{p.auc:.2f}",
        f"{p.baseline:.2f}",
    ]
    assert rows["power"][5] == "0.87" and rows["power"][7] == "0.81"
    assert rows["type-free"][:2] == ["120", "40"] and rows["type-free"][5] == "0.82"
    assert rows["type-free on precision"][5:8] == ["0.80", "-", "-"]
    assert rows["type-free on power"][5] == "0.83"
    assert rows["power"][-1] == "0.67"  # 40 failures of 60: always guessing failure
