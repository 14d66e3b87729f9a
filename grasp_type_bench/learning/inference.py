"""MAP grasp inference (paper Sec. III-C): per grasp type g, minimise

    f(theta, g) = -log sigma(w_g^T [o' || theta]) - lambda log GMM_g(theta)

over theta with a bounded quasi-/truncated-Newton method and the analytic gradient, palm pose
unbounded and preshape joints within ``PRESHAPE_PLANNING_LIMITS``; then keep the type with the
lower objective, unless one is requested.

The optimiser (:data:`OPTIMIZERS`): ``"tnc"`` (default), scipy's truncated Newton with bounds, or
``"lbfgsb"``, scipy's L-BFGS-B, the paper's. The default is TNC because it is plain C without BLAS,
as the objective is (:mod:`grasp_type_bench._linalg`), so a MAP result has the same bits whichever
BLAS kernel the CPU selects; L-BFGS-B's Fortran calls BLAS (``ddot``, ``daxpy``, ``dgemv``,
``dpotrf``, ``dtrtrs``) on the 14-D iterates, and under OpenBLAS's Sandybridge kernel it stops at
other points than under Haswell (docs/performance.md, "BLAS kernels").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit

from grasp_type_bench._linalg import matmul
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.learning.dataset import FEATURE_DIM, THETA_DIM
from grasp_type_bench.learning.models import TypeGraspModel
from grasp_type_bench.sim.constants import PRESHAPE_PLANNING_LIMITS

__all__ = [
    "OPTIMIZERS",
    "InferenceConfig",
    "InferenceResult",
    "MapPlan",
    "infer_grasp",
    "infer_type",
    "objective",
    "theta_bounds",
]

#: The optimisers of :class:`InferenceConfig` (scipy ``minimize`` methods ``TNC``, ``L-BFGS-B``).
OPTIMIZERS: tuple[str, ...] = ("tnc", "lbfgsb")


@dataclass(frozen=True)
class InferenceConfig:
    """Settings of MAP inference.

    Attributes:
        prior_weight: lambda, the weight of the log prior (paper: 0.5).
        max_iterations: Cap per type: L-BFGS-B iterations, or TNC objective evaluations (TNC's
            only cap; each of its iterations evaluates a few times).
        gtol: L-BFGS-B projected-gradient tolerance (scipy default); TNC: its own default.
        ftol: L-BFGS-B relative objective-decrease tolerance (scipy default); TNC: its own
            default.
        trust_position: Largest move of the palm position from the initial grasp [m], as box
            bounds of the optimiser, or None (the paper: unbounded; the prior alone holds the
            palm, and with a linear classifier it drifts a median 10 cm, often out of reach).
        trust_rotation: Largest change of each palm orientation angle [rad], or None.
        optimizer: ``"tnc"`` (BLAS-free, the same bits on every CPU) or ``"lbfgsb"`` (the
            paper's L-BFGS-B); see the module docstring.
    """

    prior_weight: float = 0.5
    max_iterations: int = 200
    gtol: float = 1e-5
    ftol: float = 2.220446049250313e-09
    trust_position: float | None = None
    trust_rotation: float | None = None
    optimizer: str = "tnc"

    def __post_init__(self) -> None:
        if self.optimizer not in OPTIMIZERS:
            raise ConfigError(
                f"optimizer must be one of {list(OPTIMIZERS)}; got {self.optimizer!r}"
            )
        if not (np.isfinite(self.prior_weight) and self.prior_weight >= 0):
            raise ConfigError(
                f"prior_weight must be a finite number >= 0; got {self.prior_weight!r}"
            )
        if (
            isinstance(self.max_iterations, bool)
            or not isinstance(self.max_iterations, int)
            or (self.max_iterations < 1)
        ):
            raise ConfigError(
                f"max_iterations must be an integer >= 1; got {self.max_iterations!r}"
            )
        for name in ("gtol", "ftol"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0; got {getattr(self, name)!r}")
        for name in ("trust_position", "trust_rotation"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be None or a number > 0; got {value!r}")


@dataclass(frozen=True, eq=False)
class InferenceResult:
    """Outcome of the inner optimisation for one grasp type.

    Attributes:
        grasp_type: The type optimised for (None: type-free model).
        theta: (14,) optimised configuration [m, rad].
        success_probability: sigma(w^T x) at ``theta``.
        log_prior: log GMM(theta).
        objective: f(theta).
        theta_init: (14,) the initial configuration after clipping into the bounds.
        objective_init: f(theta_init).
        success_probability_init: sigma(w^T x) at ``theta_init``.
        n_iterations: The optimiser's iterations.
        converged: Whether the optimiser reported success.
        message: The optimiser's termination message.
    """

    grasp_type: GraspType | None
    theta: np.ndarray
    success_probability: float
    log_prior: float
    objective: float
    theta_init: np.ndarray
    objective_init: float
    success_probability_init: float
    n_iterations: int
    converged: bool
    message: str


@dataclass(frozen=True, eq=False)
class MapPlan:
    """The MAP grasp over types: the chosen result and every type's result."""

    best: InferenceResult
    per_type: Mapping[GraspType, InferenceResult]

    @property
    def grasp_type(self) -> GraspType | None:
        """The chosen type."""
        return self.best.grasp_type


def theta_bounds(
    theta0: np.ndarray | None = None, config: InferenceConfig | None = None
) -> list[tuple[float | None, float | None]]:
    """Optimiser bounds: the palm pose (6) unbounded, or within the trust region around
    ``theta0`` when ``config`` sets one; the preshape (8) within PRESHAPE_PLANNING_LIMITS."""
    pose: list[tuple[float | None, float | None]] = [(None, None)] * 6
    if theta0 is not None and config is not None:
        for k, radius in ((0, config.trust_position), (3, config.trust_rotation)):
            if radius is not None:
                for i in range(k, k + 3):
                    pose[i] = (float(theta0[i] - radius), float(theta0[i] + radius))
    return pose + [(float(lo), float(hi)) for lo, hi in PRESHAPE_PLANNING_LIMITS]


def objective(
    model: TypeGraspModel, features: np.ndarray, theta: np.ndarray, prior_weight: float = 0.5
) -> tuple[float, np.ndarray]:
    """f(theta) and df/dtheta (14,) for one model at one configuration (paper Eqs. 6-7).

    -log sigma(z) is evaluated as logaddexp(0, -z) and its derivative as -sigma(-z) w_theta, so
    neither overflows for large |z|.
    """
    return _objective_at(model, matmul(features, model.coef[:FEATURE_DIM]), theta, prior_weight)


def _objective_at(
    model: TypeGraspModel, visual: np.ndarray, theta: np.ndarray, prior_weight: float
) -> tuple[float, np.ndarray]:
    """:func:`objective` given o's part of the logit, ``w_o^T o'`` (the sums of
    ``TypeGraspModel.logit`` in its order, so the same bits)."""
    w_theta = model.coef[FEATURE_DIM:]
    z = float(visual + matmul(theta, w_theta) + model.intercept)
    log_p, grad_log_p = model.log_prior_and_grad(theta)
    value = float(np.logaddexp(0.0, -z)) - prior_weight * log_p
    grad = -float(expit(-z)) * w_theta - prior_weight * grad_log_p
    return value, grad


def _check_vector(name: str, value: np.ndarray, size: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} must be a finite ({size},) vector; got shape {arr.shape}")
    return arr


def infer_type(
    model: TypeGraspModel,
    features: np.ndarray,
    theta0: np.ndarray,
    config: InferenceConfig | None = None,
) -> InferenceResult:
    """Run the configured optimiser for one model from ``theta0`` (clipped into the bounds
    first).

    Args:
        model: The type's (or the type-free) model.
        features: (15,) visual features o' of the object.
        theta0: (14,) initial configuration, e.g. the heuristic plan [m, rad].
        config: Inference settings (defaults: the paper's).
    """
    config = config or InferenceConfig()
    feats = _check_vector("features", features, FEATURE_DIM)
    lo, hi = PRESHAPE_PLANNING_LIMITS[:, 0], PRESHAPE_PLANNING_LIMITS[:, 1]
    start = _check_vector("theta0", theta0, THETA_DIM).copy()
    start[6:] = np.clip(start[6:], lo, hi)
    lam = config.prior_weight
    f0, _ = objective(model, feats, start, lam)
    if config.optimizer == "lbfgsb":
        method = "L-BFGS-B"
        options = {"maxiter": config.max_iterations, "gtol": config.gtol, "ftol": config.ftol}
    else:
        method, options = "TNC", {"maxfun": config.max_iterations}
    visual = matmul(feats, model.coef[:FEATURE_DIM])  # o's part of the logit, once a run
    res = minimize(
        lambda t: _objective_at(model, visual, t, lam),
        start,
        method=method,
        jac=True,
        bounds=theta_bounds(start, config),
        options=options,
    )
    theta = np.asarray(res.x, dtype=np.float64)
    theta[6:] = np.clip(theta[6:], lo, hi)  # the optimiser keeps bounds; guard against round-off
    value, _ = objective(model, feats, theta, lam)
    if value > f0:  # a failed line search can end above the start: never return a worse grasp
        theta, value = start, f0
    return InferenceResult(
        grasp_type=model.grasp_type,
        theta=theta,
        success_probability=float(model.success_probability(feats, theta)),
        log_prior=float(model.log_prior(theta)),
        objective=float(value),
        theta_init=start,
        objective_init=float(f0),
        success_probability_init=float(model.success_probability(feats, start)),
        n_iterations=int(res.nit),
        converged=bool(res.success),
        message=str(res.message),
    )


def infer_grasp(
    models: Mapping[GraspType, TypeGraspModel],
    features: np.ndarray,
    theta0: np.ndarray | Mapping[GraspType, np.ndarray],
    grasp_type: GraspType | str | int | None = None,
    config: InferenceConfig | None = None,
) -> MapPlan:
    """MAP over types: optimise every type, choose the lowest objective or the requested type.

    Args:
        models: One model per grasp type.
        features: (15,) visual features o'.
        theta0: (14,) initial configuration for every type, or one per type.
        grasp_type: Requested type: only that type is optimised. None: all, lowest f wins.
        config: Inference settings.

    Raises:
        ConfigError: The requested type has no model, or an initial configuration is missing.
    """
    if not models:
        raise ConfigError("infer_grasp needs at least one per-type model")
    if grasp_type is not None:
        wanted = parse_grasp_type(grasp_type)
        if wanted not in models:
            have = ", ".join(t.label for t in models)
            raise ConfigError(f"no model for grasp type {wanted.label!r}; models: {have}")
        types = [wanted]
    else:
        types = list(models)
    results: dict[GraspType, InferenceResult] = {}
    for t in types:
        if isinstance(theta0, Mapping):
            if t not in theta0:
                raise ConfigError(f"no initial configuration for grasp type {t.label!r}")
            start = theta0[t]
        else:
            start = theta0
        # The mapping key names the type (a type-free model may serve as any type's model).
        results[t] = replace(infer_type(models[t], features, start, config), grasp_type=t)
    best = min(results.values(), key=lambda r: r.objective)
    return MapPlan(best=best, per_type=results)
