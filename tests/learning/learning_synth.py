"""Synthetic grasp datasets with a known answer, for the learning tests and benchmark.

Success follows a known logistic model of [o' || theta]; theta is spread around a few palm poses
with preshapes inside ``PRESHAPE_PLANNING_LIMITS``.
"""

from __future__ import annotations

import numpy as np

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import NO_TYPE, GraspDataset
from grasp_type_bench.learning.models import TypeGraspModel
from grasp_type_bench.sim.constants import PRESHAPE_PLANNING_LIMITS


def true_weights(grasp_type: GraspType) -> np.ndarray:
    """(29,) weights of the known success model of one type."""
    rng = np.random.default_rng(100 + int(grasp_type))
    return rng.normal(0.0, 1.5, size=29)


def synthetic_thetas(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 14) configurations: palm pose near the object, preshape inside the planning bounds."""
    lo, hi = PRESHAPE_PLANNING_LIMITS[:, 0], PRESHAPE_PLANNING_LIMITS[:, 1]
    pose = rng.normal(0.0, 0.05, size=(n, 3))
    rpy = rng.normal(0.0, 0.3, size=(n, 3))
    pre = lo + (hi - lo) * rng.uniform(0.1, 0.9, size=(n, 8))
    return np.hstack([pose, rpy, pre])


def synthetic_dataset(
    n_per_type: int = 120, seed: int = 0, grids: bool = False, protocol_hash: str = "synthetic"
) -> GraspDataset:
    """A dataset whose labels come from the known logistic model of each type."""
    rng = np.random.default_rng(seed)
    parts = []
    for t in GraspType:
        feats = rng.normal(0.0, 1.0, size=(n_per_type, 15))
        theta = synthetic_thetas(rng, n_per_type)
        x = np.hstack([feats, theta])
        p = 1.0 / (1.0 + np.exp(-(x @ true_weights(t) - 1.0)))
        label = rng.uniform(size=n_per_type) < p
        executed = np.where(label, int(t), NO_TYPE)
        vox = None
        if grids:
            vox = rng.uniform(size=(n_per_type, 20, 20, 20)) < 0.1
        parts.append(
            GraspDataset(
                theta=theta,
                planned_type=np.full(n_per_type, int(t)),
                executed_type=executed,
                label=label,
                features=None if grids else feats,
                grids=vox,
                protocol_hash=protocol_hash,
                extras={"object_id": np.array([f"obj{i % 7}" for i in range(n_per_type)])},
            )
        )
    return GraspDataset.concatenate(parts)


def random_model(
    seed: int, n_components: int = 4, grasp_type: GraspType | None = GraspType.PRECISION
) -> TypeGraspModel:
    """A hand-made model with well-conditioned covariances (eigenvalues in [0.02, 0.5])."""
    rng = np.random.default_rng(seed)
    covs = []
    for _ in range(n_components):
        q, _ = np.linalg.qr(rng.normal(size=(14, 14)))
        covs.append(q @ np.diag(rng.uniform(0.02, 0.5, size=14)) @ q.T)
    means = synthetic_thetas(rng, n_components)
    weights = rng.dirichlet(np.ones(n_components))
    return TypeGraspModel(
        grasp_type=grasp_type,
        coef=rng.normal(0.0, 1.0, size=29),
        intercept=float(rng.normal()),
        gmm_weights=weights,
        gmm_means=means,
        gmm_covariances=np.array(covs),
    )
