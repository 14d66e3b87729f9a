"""Training: the shared PCA-15 over voxel grids, one model per grasp type and the type-free model.

``train_models`` is pure: same dataset and config, same models (the training-set draw is seeded,
the GMM's random state fixed, the classifier's solver deterministic).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import FEATURE_DIM, GraspDataset, compose_training_set
from grasp_type_bench.learning.errors import DatasetError
from grasp_type_bench.learning.models import GraspModelConfig, TypeGraspModel

if TYPE_CHECKING:
    from grasp_type_bench.perception.pca import VoxelPCA

__all__ = ["GridEncoder", "TrainedModels", "dataset_features", "train_models"]


class GridEncoder(Protocol):
    """What the learning stage needs of perception's ``VoxelPCA``."""

    def transform(self, grids: np.ndarray) -> np.ndarray:
        """(N, 20, 20, 20) occupancy grids -> (N, 15) features."""
        ...


@dataclass(frozen=True, eq=False)
class TrainedModels:
    """A complete planner model: PCA, one model per grasp type, and the type-free model.

    Attributes:
        type_models: One :class:`TypeGraspModel` per grasp type (the type-aware planner's).
        type_free: The M = 1 model over all training grasps (the type-free planner's).
        pca: The voxel-grid PCA the features come from, or None when the models were trained on
            precomputed features (then they cannot plan from a depth image).
        config: The training configuration.
        protocol_hash: Hash of the collection protocol of the training data ("" if unknown).
        metadata: JSON-serialisable provenance (training-set sizes, source rows, versions).
    """

    type_models: Mapping[GraspType, TypeGraspModel]
    type_free: TypeGraspModel
    pca: VoxelPCA | None
    config: GraspModelConfig
    protocol_hash: str = ""
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def features(self, dataset: GraspDataset) -> np.ndarray:
        """(N, 15) features o' of a dataset's rows as these models see them.

        Grids go through this model's PCA when both exist; otherwise the stored features are used.
        """
        return dataset_features(dataset, self.pca)


def dataset_features(dataset: GraspDataset, pca: GridEncoder | None) -> np.ndarray:
    """(N, 15) features: ``pca.transform(grids)`` if both exist, else ``dataset.features``."""
    if pca is not None and dataset.grids is not None:
        feats = np.asarray(pca.transform(dataset.grids), dtype=np.float64)
    elif dataset.features is not None:
        feats = dataset.features
    else:
        raise DatasetError(
            "the dataset stores only voxel grids and no PCA was given to turn them into features"
        )
    if feats.shape != (len(dataset), FEATURE_DIM):
        raise DatasetError(f"features must be (N, {FEATURE_DIM}); got {feats.shape}")
    return feats


def _fit_pca(grids: np.ndarray, config: GraspModelConfig) -> VoxelPCA:
    # Imported here: perception is a sibling stage and only needed when grids are given.
    from grasp_type_bench.perception.pca import VoxelPCA

    return VoxelPCA.fit(grids, n_components=config.pca_components)


def train_models(dataset: GraspDataset, config: GraspModelConfig | None = None) -> TrainedModels:
    """Compose the paper's training set from ``dataset`` and fit every model on it.

    Steps: draw k successes + ``failure_ratio * k`` failures per type (seeded); fit the PCA over
    the grids of all drawn grasps (all types) when the dataset has grids; fit each type's
    classifier and prior on that type's rows; fit the type-free model on all rows. The models'
    metadata keep the dataset's execution protocol when it records one, and the learned planners
    refuse envs with other settings.

    Args:
        dataset: All collected trials (features or grids).
        config: Training configuration (defaults: the paper's).

    Raises:
        InsufficientDataError: A type has too few successes or failures.
    """
    config = config or GraspModelConfig()
    train = compose_training_set(
        dataset, k=config.k, failure_ratio=config.failure_ratio, seed=config.seed
    )
    pca = _fit_pca(train.grids, config) if train.grids is not None else None
    feats = dataset_features(train, pca)
    type_models = {}
    for t in GraspType:
        rows = train.planned_type == int(t)
        type_models[t] = TypeGraspModel.fit(
            feats[rows], train.theta[rows], train.label[rows], config, grasp_type=t
        )
    type_free = TypeGraspModel.fit(feats, train.theta, train.label, config, grasp_type=None)
    from grasp_type_bench import __version__

    metadata = {
        "package_version": __version__,
        "n_train": len(train),
        "n_train_per_type": {t.label: int(np.sum(train.planned_type == int(t))) for t in GraspType},
        "features_from": "pca" if pca is not None else "dataset",
        "n_source_rows": len(dataset),
        "source_index": [int(i) for i in train.extras["source_index"]],
        "config": asdict(config),
    }
    if dataset.execution_protocol is not None:  # the planners check it against their env
        metadata["execution_protocol"] = dict(dataset.execution_protocol)
    return TrainedModels(
        type_models=type_models,
        type_free=type_free,
        pca=pca,
        config=config,
        protocol_hash=dataset.protocol_hash,
        metadata=metadata,
    )
