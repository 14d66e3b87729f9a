"""The per-type model: fit, rebuilt scikit-learn objects, training with grids and the PCA."""

from __future__ import annotations

import numpy as np
import pytest
from learning_synth import random_model, synthetic_dataset

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import compose_training_set
from grasp_type_bench.learning.models import GraspModelConfig, TypeGraspModel
from grasp_type_bench.learning.training import train_models


def test_numpy_terms_match_the_rebuilt_sklearn_objects() -> None:
    model = random_model(5, 4)
    rng = np.random.default_rng(0)
    feats = rng.normal(size=(10, 15))
    theta = model.gmm_means[rng.integers(4, size=10)] + rng.normal(0, 0.1, size=(10, 14))
    x = np.hstack([feats, theta])
    np.testing.assert_allclose(
        model.success_probability(feats, theta),
        model.classifier().predict_proba(x)[:, 1],
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        model.log_prior(theta), model.prior().score_samples(theta), rtol=1e-10
    )
    value, _ = model.log_prior_and_grad(theta[0])
    assert value == pytest.approx(float(model.log_prior(theta[0])), rel=1e-12)


def test_fit_uses_paper_hyperparameters_and_the_prior_choice() -> None:
    ds = synthetic_dataset(seed=2)
    train = compose_training_set(ds, k=20)
    rows = train.planned_type == int(GraspType.POWER)
    feats, theta, label = train.features[rows], train.theta[rows], train.label[rows]
    on_succ = TypeGraspModel.fit(feats, theta, label, GraspModelConfig(), GraspType.POWER)
    on_all = TypeGraspModel.fit(
        feats, theta, label, GraspModelConfig(prior_on="all"), GraspType.POWER
    )
    assert on_succ.n_components == 4 and on_succ.gmm_covariances.shape == (4, 14, 14)
    # The classifier is the same; the prior differs: its means lie in the hull of what it saw.
    np.testing.assert_allclose(on_succ.coef, on_all.coef)
    seen_succ = theta[label]
    assert np.all(on_succ.gmm_means.min(axis=0) >= seen_succ.min(axis=0) - 1e-9)
    assert not np.allclose(on_succ.gmm_means, on_all.gmm_means)
    from sklearn.linear_model import LogisticRegression

    ref = LogisticRegression(C=1.0, max_iter=1000).fit(np.hstack([feats, theta]), label)
    np.testing.assert_allclose(on_succ.coef, ref.coef_[0], rtol=1e-10)


def test_config_validation_messages() -> None:
    with pytest.raises(ConfigError, match=r"k must be an integer >= 2; got 1"):
        GraspModelConfig(k=1)
    with pytest.raises(ConfigError, match=r"prior_on must be 'successes' or 'all'; got 'failures'"):
        GraspModelConfig(prior_on="failures")  # type: ignore[arg-type]


def test_training_is_deterministic_and_has_every_model() -> None:
    ds = synthetic_dataset(seed=4)
    a, b = train_models(ds), train_models(ds)
    assert set(a.type_models) == set(GraspType) and a.type_free.grasp_type is None
    for t in GraspType:
        np.testing.assert_array_equal(a.type_models[t].coef, b.type_models[t].coef)
        np.testing.assert_array_equal(a.type_models[t].gmm_means, b.type_models[t].gmm_means)
    assert a.metadata["n_train"] == 120 and a.pca is None
    assert a.protocol_hash == "synthetic"


def test_training_on_grids_fits_the_shared_pca_over_all_types() -> None:
    ds = synthetic_dataset(n_per_type=80, seed=5, grids=True)
    models = train_models(ds, GraspModelConfig(k=10))
    assert models.pca is not None and models.pca.n_components == 15
    assert models.pca.n_samples == 60  # 10 + 20 per type, both types
    train = compose_training_set(ds, k=10)
    from grasp_type_bench.perception.pca import VoxelPCA

    ref = VoxelPCA.fit(train.grids, n_components=15)
    np.testing.assert_allclose(models.features(train), ref.transform(train.grids), atol=1e-10)
