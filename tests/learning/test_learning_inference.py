"""MAP inference: analytic gradient, bounds, known optima, type selection."""

from __future__ import annotations

import numpy as np
import pytest
from learning_synth import random_model, synthetic_dataset, synthetic_thetas

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.inference import (
    InferenceConfig,
    infer_grasp,
    infer_type,
    objective,
    theta_bounds,
)
from grasp_type_bench.learning.models import GraspModelConfig, TypeGraspModel
from grasp_type_bench.learning.training import train_models
from grasp_type_bench.sim.constants import PRESHAPE_PLANNING_LIMITS

LO, HI = PRESHAPE_PLANNING_LIMITS[:, 0], PRESHAPE_PLANNING_LIMITS[:, 1]


def central_gradient(fun, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    grad = np.empty_like(x)
    for i in range(x.size):
        step = np.zeros_like(x)
        step[i] = h * max(1.0, abs(x[i]))
        grad[i] = (fun(x + step) - fun(x - step)) / (2.0 * step[i])
    return grad


def broad_model(
    mean: np.ndarray, coef: np.ndarray, var: float = 1.0, intercept: float = 0.0
) -> TypeGraspModel:
    """One isotropic Gaussian prior N(mean, var I) and the given classifier weights."""
    return TypeGraspModel(
        grasp_type=GraspType.POWER,
        coef=coef,
        intercept=intercept,
        gmm_weights=np.ones(1),
        gmm_means=mean[None, :],
        gmm_covariances=var * np.eye(14)[None],
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("n_components", [1, 2, 4])
def test_gradient_matches_central_differences(seed: int, n_components: int) -> None:
    model = random_model(seed, n_components)
    rng = np.random.default_rng(seed + 10)
    for _ in range(5):
        feats = rng.normal(size=15)
        # Points between the components, where responsibilities are mixed.
        theta = synthetic_thetas(rng, 1)[0]
        value, grad = objective(model, feats, theta, 0.5)
        fd = central_gradient(lambda t, f=feats: objective(model, f, t, 0.5)[0], theta)
        assert np.isfinite(value)
        assert np.linalg.norm(grad - fd) <= 1e-5 * np.linalg.norm(grad)


def test_gradient_of_fitted_models_matches_central_differences() -> None:
    config = GraspModelConfig(reg_covar=1e-3)
    models = train_models(synthetic_dataset(seed=3), config)
    rng = np.random.default_rng(4)
    for model in [*models.type_models.values(), models.type_free]:
        for _ in range(3):
            k = rng.integers(model.n_components)
            theta = model.gmm_means[k] + rng.normal(0.0, 0.02, size=14)
            feats = rng.normal(size=15)
            _, grad = objective(model, feats, theta, 0.5)
            fd = central_gradient(
                lambda t, f=feats, m=model: objective(m, f, t, 0.5)[0], theta, 1e-7
            )
            assert np.linalg.norm(grad - fd) <= 1e-5 * np.linalg.norm(grad)


def test_objective_is_stable_for_extreme_logits() -> None:
    model = random_model(0, 2)
    feats = np.full(15, 1e4)  # |w^T x| ~ 1e4: sigma underflows or saturates
    for sign in (1.0, -1.0):
        value, grad = objective(model, sign * feats, model.gmm_means[0], 0.5)
        assert np.isfinite(value) and np.all(np.isfinite(grad))


def test_bounds_palm_free_preshape_within_planning_limits() -> None:
    assert theta_bounds()[:6] == [(None, None)] * 6
    assert theta_bounds()[6:] == [(float(a), float(b)) for a, b in PRESHAPE_PLANNING_LIMITS]
    # Strong classifier weights push every preshape joint against a bound; the very negative
    # intercept keeps sigma(w^T x) far from saturation inside the bounds.
    mean = np.concatenate([np.zeros(6), 0.5 * (LO + HI)])
    coef = np.concatenate([np.zeros(15), np.zeros(6), np.array([50.0, -50.0] * 4)])
    model = broad_model(mean, coef, var=10.0, intercept=-1000.0)
    start = mean.copy()
    start[6:] = np.where(np.arange(8) % 2 == 0, LO - 1.0, HI + 1.0)  # outside: clipped first
    res = infer_type(model, np.zeros(15), start)
    assert np.all(res.theta_init[6:] >= LO) and np.all(res.theta_init[6:] <= HI)
    assert np.all(res.theta[6:] >= LO) and np.all(res.theta[6:] <= HI)
    np.testing.assert_allclose(res.theta[6:], np.where(coef[21:] > 0, HI, LO), atol=1e-9)


def test_inference_reaches_the_known_optimum_and_raises_success_probability() -> None:
    # One isotropic Gaussian N(mu, s2 I): at the optimum of the free dimensions
    # theta - mu = (s2 / lambda) sigma(-z) w_theta, so the displacement is parallel to w_theta.
    rng = np.random.default_rng(7)
    mean = np.concatenate([np.zeros(6), 0.5 * (LO + HI)])
    coef = np.concatenate([rng.normal(size=15), rng.normal(0.0, 0.05, size=14)])
    feats = rng.normal(size=15)
    coef[:15] *= -2.0 / max(abs(feats @ coef[:15]), 1e-9) * np.sign(feats @ coef[:15])
    model = broad_model(mean, coef, var=0.01)
    res = infer_type(model, feats, mean, InferenceConfig(gtol=1e-10, ftol=1e-14))
    assert res.converged
    assert res.success_probability > res.success_probability_init
    assert res.objective < res.objective_init
    z = model.logit(feats, res.theta)
    expected = mean + (0.01 / 0.5) * (1.0 / (1.0 + np.exp(z))) * coef[15:]
    np.testing.assert_allclose(res.theta, expected, atol=1e-7)
    assert res.n_iterations >= 1


def _shifted(model: TypeGraspModel, grasp_type: GraspType, intercept: float) -> TypeGraspModel:
    return TypeGraspModel(
        grasp_type=grasp_type,
        coef=model.coef,
        intercept=intercept,
        gmm_weights=model.gmm_weights,
        gmm_means=model.gmm_means,
        gmm_covariances=model.gmm_covariances,
    )


def test_type_selection_picks_the_lower_objective_and_honours_a_request() -> None:
    models = {GraspType.PRECISION: random_model(0, 4), GraspType.POWER: random_model(1, 4)}
    rng = np.random.default_rng(0)
    chosen = []
    for _ in range(6):
        feats = rng.normal(size=15)
        theta0 = synthetic_thetas(rng, 1)[0]
        plan = infer_grasp(models, feats, theta0)
        assert set(plan.per_type) == set(GraspType)
        lowest = min(plan.per_type.values(), key=lambda r: r.objective)
        assert plan.best is lowest and plan.grasp_type == lowest.grasp_type
        chosen.append(plan.grasp_type)
        for t in GraspType:
            only = infer_grasp(models, feats, theta0, grasp_type=t.label)
            assert list(only.per_type) == [t] and only.grasp_type is t
            np.testing.assert_allclose(only.best.theta, plan.per_type[t].theta)
    assert set(chosen) == set(GraspType)  # these models disagree: both types get picked


@pytest.mark.parametrize("winner", list(GraspType))
def test_the_type_with_the_better_classifier_wins(winner: GraspType) -> None:
    # Same prior and weights; the winner's intercept is higher, so its f is lower at every theta.
    base = random_model(3, 2)
    models = {t: _shifted(base, t, 5.0 if t is winner else -5.0) for t in GraspType}
    plan = infer_grasp(models, np.zeros(15), base.gmm_means[0])
    assert plan.grasp_type is winner
    loser = next(t for t in GraspType if t is not winner)
    assert plan.per_type[winner].objective < plan.per_type[loser].objective


def test_per_type_initial_configurations() -> None:
    models = {GraspType.PRECISION: random_model(0, 2), GraspType.POWER: random_model(1, 2)}
    rng = np.random.default_rng(1)
    starts = {t: synthetic_thetas(rng, 1)[0] for t in GraspType}
    plan = infer_grasp(models, np.zeros(15), starts)
    for t in GraspType:
        np.testing.assert_allclose(plan.per_type[t].theta_init, starts[t])
    with pytest.raises(ConfigError, match="no initial configuration for grasp type 'power'"):
        infer_grasp(models, np.zeros(15), {GraspType.PRECISION: starts[GraspType.PRECISION]})


def test_requesting_a_type_without_model_raises() -> None:
    models = {GraspType.PRECISION: random_model(0, 2)}
    with pytest.raises(ConfigError, match=r"no model for grasp type 'power'; models: precision"):
        infer_grasp(models, np.zeros(15), np.zeros(14), grasp_type="power")


def test_bad_inputs_raise() -> None:
    model = random_model(0, 1)
    with pytest.raises(
        ConfigError, match=r"theta0 must be a finite \(14,\) vector; got shape \(13,\)"
    ):
        infer_type(model, np.zeros(15), np.zeros(13))
    with pytest.raises(ConfigError, match=r"prior_weight must be a finite number >= 0; got -1"):
        InferenceConfig(prior_weight=-1)


def test_a_worse_optimiser_result_is_never_returned(monkeypatch: pytest.MonkeyPatch) -> None:
    # L-BFGS-B can end above its start (a failed line search): the start is returned instead.
    import scipy.optimize

    import grasp_type_bench.learning.inference as inference

    model = random_model(0, 2)
    feats, start = np.zeros(15), model.gmm_means[0].copy()

    def worse(fun, x0, **kwargs):
        result = scipy.optimize.minimize(fun, x0, **kwargs)
        result.x = np.asarray(x0) + 0.5  # far from the prior's mode: a higher objective
        return result

    monkeypatch.setattr(inference, "minimize", worse)
    res = infer_type(model, feats, start)
    f_start = objective(model, feats, start, 0.5)[0]
    assert objective(model, feats, start + 0.5, 0.5)[0] > f_start  # the result was worse
    np.testing.assert_array_equal(res.theta, res.theta_init)
    assert res.objective == pytest.approx(f_start) and res.objective == res.objective_init


def test_the_type_is_chosen_by_objective_not_by_success_probability() -> None:
    # Precision: certain success (intercept +8) under a prior centred 1 m from the start, which
    # the trust region keeps it from reaching: a high objective. Power: an even chance at its
    # prior's mode. The lower objective (power) wins though precision's probability is higher.
    start = np.concatenate([np.zeros(6), 0.5 * (LO + HI)])
    far = start.copy()
    far[0] += 1.0
    flat = np.zeros(29)
    models = {
        GraspType.PRECISION: _shifted(broad_model(far, flat, var=0.01), GraspType.PRECISION, 8.0),
        GraspType.POWER: _shifted(broad_model(start, flat, var=0.01), GraspType.POWER, 0.0),
    }
    config = InferenceConfig(trust_position=0.01, trust_rotation=0.01)
    plan = infer_grasp(models, np.zeros(15), start, config=config)
    precision, power = plan.per_type[GraspType.PRECISION], plan.per_type[GraspType.POWER]
    assert precision.success_probability > 0.99 > 0.5 == pytest.approx(power.success_probability)
    assert precision.objective > power.objective
    assert plan.grasp_type is GraspType.POWER and plan.best is power
