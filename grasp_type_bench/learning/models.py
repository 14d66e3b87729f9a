"""The per-type grasp model of the paper (Sec. III): a logistic-regression success classifier on
x = [o' || theta] and a Gaussian-mixture prior over theta.

Parameters are kept as plain arrays (what the model file stores); scikit-learn objects are only
used to fit them and can be rebuilt from them (:meth:`TypeGraspModel.classifier`,
:meth:`TypeGraspModel.prior`). Evaluation of the log-likelihood terms and their gradients is
vectorised numpy, fast enough to sit inside the optimiser, and BLAS-free
(:mod:`grasp_type_bench._linalg`): a plan has the same bits whichever BLAS kernel the CPU selects.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from grasp_type_bench._linalg import cholesky, lower_inverse, matmul
from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import FEATURE_DIM, THETA_DIM
from grasp_type_bench.learning.errors import DatasetError

if TYPE_CHECKING:
    # scikit-learn fits the models and rebuilds its objects from them; planning needs neither,
    # so it is imported where it is used (300 ms a benchmark worker does not pay)
    from sklearn.linear_model import LogisticRegression
    from sklearn.mixture import GaussianMixture

__all__ = ["GraspModelConfig", "TypeGraspModel", "make_classifier"]

PriorOn = Literal["successes", "all"]
_LOG_2PI = float(np.log(2.0 * np.pi))


@dataclass(frozen=True)
class GraspModelConfig:
    """How the grasp models are trained (defaults: the paper and its code, docs/method.md §1).

    Attributes:
        k: Successes per type in the training set (failures: ``failure_ratio * k``). >= 2 so
            every leave-one-out fold still holds both classes.
        failure_ratio: Failures per success in the training set (paper: 2).
        seed: Seed of the training-set draw.
        prior_on: Fit the GMM prior on the training set's "successes" (paper text) or on "all"
            its grasps (the authors' code).
        n_components: GMM components (paper: 4).
        n_init: GMM EM restarts (code: 5).
        gmm_random_state: GMM random state (code: 0).
        reg_covar: Added to the GMM covariance diagonals (scikit-learn default).
        C: Inverse L2 regularisation strength of the classifier (scikit-learn default 1).
        standardize: Scale each input of the classifier to zero mean and unit variance before
            the fit (folded into the stored weights afterwards: still a logistic regression on
            the raw inputs), so the penalty treats metres, radians and PCA scores alike. The
            paper: False.
        max_iter: Classifier solver iterations (raised from scikit-learn's 100 so lbfgs converges
            on unscaled features).
        pca_components: Visual feature dimension when the PCA is fit from grids (paper: 15).
    """

    k: int = 20
    failure_ratio: int = 2
    seed: int = 0
    prior_on: PriorOn = "successes"
    n_components: int = 4
    n_init: int = 5
    gmm_random_state: int = 0
    reg_covar: float = 1e-6
    C: float = 1.0
    standardize: bool = False
    max_iter: int = 1000
    pca_components: int = FEATURE_DIM

    def __post_init__(self) -> None:
        for name, low in (
            ("k", 2),
            ("failure_ratio", 1),
            ("seed", 0),
            ("n_components", 1),
            ("n_init", 1),
            ("gmm_random_state", 0),
            ("max_iter", 1),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ConfigError(f"{name} must be an integer >= {low}; got {value!r}")
        if self.prior_on not in ("successes", "all"):
            raise ConfigError(f"prior_on must be 'successes' or 'all'; got {self.prior_on!r}")
        if not (self.C > 0 and np.isfinite(self.C)):
            raise ConfigError(f"C must be a positive finite number; got {self.C!r}")
        if not isinstance(self.standardize, bool):
            raise ConfigError(f"standardize must be True or False; got {self.standardize!r}")
        if not (self.reg_covar >= 0 and np.isfinite(self.reg_covar)):
            raise ConfigError(f"reg_covar must be >= 0; got {self.reg_covar!r}")
        if self.pca_components != FEATURE_DIM:
            raise ConfigError(
                f"pca_components must be {FEATURE_DIM} (the model's feature layout); "
                f"got {self.pca_components!r}"
            )


def make_classifier(config: GraspModelConfig) -> Any:
    """An unfitted success classifier with the configured hyper-parameters: a logistic
    regression, behind a standard scaler when ``config.standardize``."""
    from sklearn.linear_model import LogisticRegression

    clf = LogisticRegression(C=config.C, max_iter=config.max_iter)
    if config.standardize:
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        return make_pipeline(StandardScaler(), clf)
    return clf


def _linear_weights(fitted: Any) -> tuple[np.ndarray, float]:
    """(coef, intercept) of the fitted classifier on the raw inputs: a scaler in front is
    folded into the weights, so the model stays one logistic regression on x = [o' || theta]
    (the same inference, the same gradient)."""
    if hasattr(fitted, "steps"):
        scaler, lr = fitted.steps[0][1], fitted.steps[-1][1]
        coef = lr.coef_[0] / scaler.scale_
        return coef, float(lr.intercept_[0] - coef @ scaler.mean_)
    return fitted.coef_[0], float(fitted.intercept_[0])


def _logsumexp(values: np.ndarray) -> np.ndarray:
    """Stable log(sum(exp(values))) over the last axis (max-shifted).

    Hand-written rather than ``scipy.special.logsumexp``: that costs ~90 us per call here, half
    the time of one objective evaluation inside L-BFGS-B.
    """
    peak = np.max(values, axis=-1, keepdims=True)
    if not np.all(np.isfinite(peak)):  # all -inf (or a nan): leave it to the arithmetic
        peak = np.where(np.isfinite(peak), peak, 0.0)
    return np.asarray(np.log(np.sum(np.exp(values - peak), axis=-1)) + peak[..., 0])


def _precision_cholesky(covariances: np.ndarray) -> np.ndarray:
    """(K, D, D) upper factors P with P P^T = Sigma^-1, scikit-learn's ``precisions_cholesky_``:
    P = L^-T for the Cholesky factor L of Sigma, both computed without BLAS (_linalg)."""
    out = np.empty_like(covariances)
    for k, cov in enumerate(covariances):
        try:
            out[k] = lower_inverse(cholesky(cov)).T
        except ValueError as exc:
            # re-raised as the error numpy.linalg.cholesky raised before (callers catch it)
            raise np.linalg.LinAlgError(f"GMM covariance {k}: {exc}") from None
    return out


@dataclass(frozen=True, eq=False)
class TypeGraspModel:
    """Classifier + prior for one grasp type (or for all grasps: the type-free model).

    Attributes:
        grasp_type: The type the model was fit on, or None for the type-free model.
        coef: (29,) classifier weights over x = [o' (15) || theta (14)].
        intercept: Classifier bias.
        gmm_weights: (K,) mixture weights pi_k.
        gmm_means: (K, 14) component means mu_k.
        gmm_covariances: (K, 14, 14) full covariances Sigma_k.
    """

    grasp_type: GraspType | None
    coef: np.ndarray
    intercept: float
    gmm_weights: np.ndarray
    gmm_means: np.ndarray
    gmm_covariances: np.ndarray

    def __post_init__(self) -> None:
        dim = FEATURE_DIM + THETA_DIM
        # C order whatever was given (fitted or loaded): the same numbers in another memory
        # order take other BLAS code paths and round differently
        coef = np.ascontiguousarray(self.coef, dtype=np.float64).reshape(-1)
        if coef.shape != (dim,):
            raise DatasetError(f"classifier coef must have {dim} entries; got {coef.shape}")
        weights = np.ascontiguousarray(self.gmm_weights, dtype=np.float64)
        k = weights.shape[0]
        means = np.ascontiguousarray(self.gmm_means, dtype=np.float64)
        covs = np.ascontiguousarray(self.gmm_covariances, dtype=np.float64)
        if (
            weights.ndim != 1
            or means.shape != (k, THETA_DIM)
            or covs.shape != (k, THETA_DIM, THETA_DIM)
        ):
            raise DatasetError(
                f"GMM arrays must be (K,), (K, 14), (K, 14, 14); got {weights.shape}, "
                f"{means.shape}, {covs.shape}"
            )
        prec_chol = _precision_cholesky(covs)
        object.__setattr__(self, "coef", coef)
        object.__setattr__(self, "intercept", float(self.intercept))
        object.__setattr__(self, "gmm_weights", weights)
        object.__setattr__(self, "gmm_means", means)
        object.__setattr__(self, "gmm_covariances", covs)
        # Derived, not stored: P_k and log(pi_k) + log|P_k| - D/2 log(2 pi) per component.
        object.__setattr__(self, "_prec_chol", prec_chol)
        log_det = np.sum(np.log(np.diagonal(prec_chol, axis1=1, axis2=2)), axis=1)
        object.__setattr__(
            self, "_log_const", np.log(weights) + log_det - 0.5 * THETA_DIM * _LOG_2PI
        )

    @property
    def n_components(self) -> int:
        """Number of GMM components K."""
        return int(self.gmm_weights.shape[0])

    # -- fitting ----------------------------------------------------------------------------------
    @classmethod
    def fit(
        cls,
        features: np.ndarray,
        theta: np.ndarray,
        label: np.ndarray,
        config: GraspModelConfig,
        grasp_type: GraspType | None = None,
    ) -> TypeGraspModel:
        """Fit the classifier on all rows and the prior on the rows ``config.prior_on`` selects.

        Args:
            features: (N, 15) visual features o'.
            theta: (N, 14) grasp configurations [m, rad].
            label: (N,) bool success labels; both classes must occur.
            config: Hyper-parameters.
            grasp_type: Recorded on the model (None: type-free).
        """
        label = np.asarray(label, dtype=np.bool_)
        if label.all() or not label.any():
            raise DatasetError(
                f"the classifier needs successes and failures; got {int(label.sum())} successes "
                f"of {label.size} grasps"
            )
        x = np.hstack([features, theta])
        coef, intercept = _linear_weights(make_classifier(config).fit(x, label.astype(np.int64)))
        prior_rows = theta[label] if config.prior_on == "successes" else theta
        if prior_rows.shape[0] < config.n_components:
            raise DatasetError(
                f"the GMM prior needs at least n_components = {config.n_components} grasps; "
                f"got {prior_rows.shape[0]}"
            )
        from sklearn.mixture import GaussianMixture

        gmm = GaussianMixture(
            n_components=config.n_components,
            covariance_type="full",
            init_params="kmeans",
            n_init=config.n_init,
            reg_covar=config.reg_covar,
            random_state=config.gmm_random_state,
        )
        with warnings.catch_warnings():
            # k-means on a handful of near-duplicate preshapes may find fewer distinct clusters.
            warnings.simplefilter("ignore", category=UserWarning)
            gmm.fit(prior_rows)
        return cls(
            grasp_type=grasp_type,
            coef=coef,
            intercept=intercept,
            gmm_weights=gmm.weights_,
            gmm_means=gmm.means_,
            gmm_covariances=gmm.covariances_,
        )

    # -- rebuilt scikit-learn objects --------------------------------------------------------------
    def classifier(self) -> LogisticRegression:
        """A fitted :class:`LogisticRegression` rebuilt from the stored weights."""
        from sklearn.linear_model import LogisticRegression

        clf = LogisticRegression()
        clf.coef_ = self.coef[None, :].copy()
        clf.intercept_ = np.array([self.intercept])
        clf.classes_ = np.array([0, 1])
        clf.n_features_in_ = FEATURE_DIM + THETA_DIM
        clf.n_iter_ = np.array([0], dtype=np.int32)
        return clf

    def prior(self) -> GaussianMixture:
        """A fitted :class:`GaussianMixture` rebuilt from the stored parameters."""
        from sklearn.mixture import GaussianMixture

        gmm = GaussianMixture(n_components=self.n_components, covariance_type="full")
        gmm.weights_ = self.gmm_weights.copy()
        gmm.means_ = self.gmm_means.copy()
        gmm.covariances_ = self.gmm_covariances.copy()
        prec_chol: np.ndarray = self._prec_chol  # type: ignore[attr-defined]
        gmm.precisions_cholesky_ = prec_chol.copy()
        gmm.precisions_ = np.einsum("kij,klj->kil", prec_chol, prec_chol)
        gmm.converged_ = True
        gmm.n_iter_ = 0
        gmm.lower_bound_ = -np.inf
        gmm.n_features_in_ = THETA_DIM
        return gmm

    # -- evaluation --------------------------------------------------------------------------------
    def logit(self, features: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """w^T x + b for (..., 15) features and (..., 14) configurations; shape (...)."""
        w_o, w_t = self.coef[:FEATURE_DIM], self.coef[FEATURE_DIM:]
        return np.asarray(matmul(features, w_o) + matmul(theta, w_t) + self.intercept)

    def success_probability(self, features: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Predicted p(y = 1 | theta, o') = sigma(w^T x + b); shape (...)."""
        return np.asarray(np.exp(-np.logaddexp(0.0, -self.logit(features, theta))))

    def log_prior(self, theta: np.ndarray) -> np.ndarray:
        """log sum_k pi_k N(theta | mu_k, Sigma_k) for (..., 14) configurations; shape (...)."""
        theta = np.asarray(theta, dtype=np.float64)
        diff = theta[..., None, :] - self.gmm_means  # (..., K, D)
        y = np.einsum("...ki,kij->...kj", diff, self._prec_chol)  # type: ignore[attr-defined]
        log_comp = self._log_const - 0.5 * np.sum(y * y, axis=-1)  # type: ignore[attr-defined]
        return _logsumexp(log_comp)

    def log_prior_and_grad(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """log GMM(theta) and its gradient (14,) at one configuration (14,).

        d/dtheta log GMM = -sum_k r_k Sigma_k^-1 (theta - mu_k), r_k the responsibilities
        (paper Eq. for df/dtheta), with Sigma^-1 = P P^T.
        """
        prec_chol: np.ndarray = self._prec_chol  # type: ignore[attr-defined]
        diff = theta - self.gmm_means  # (K, D)
        # the products and sums of _linalg.matmul, written out (the same bits, checked on
        # 20 000 random cases; a third less time: this runs at every MAP step)
        # y_k = P_k^T (theta - mu_k)
        y = np.multiply(diff[:, :, None], prec_chol, order="C").sum(axis=-2)
        log_comp = self._log_const - 0.5 * np.sum(y * y, axis=1)  # type: ignore[attr-defined]
        total = float(_logsumexp(log_comp))
        resp = np.exp(log_comp - total)
        # -sum_k r_k P_k P_k^T d_k
        step = np.multiply(prec_chol, y[:, None, :], order="C").sum(axis=-1)
        grad = -np.multiply(resp[:, None], step).sum(axis=0)
        return total, grad
