"""Learning: grasp datasets, the type-aware and type-free grasp models, MAP grasp inference and
the learned planners (Lu & Hermans 2019, Sec. III). See ``docs/learning.md``.

The planners (``type-aware``, ``type-free``) live in :mod:`grasp_type_bench.learning.planner`
and are registered when the planner registry first looks up names; import that module directly
to use the classes.

Names are re-exported lazily, so ``import grasp_type_bench.learning`` (the CLI) does not load
scikit-learn and scipy until a model is needed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from grasp_type_bench._lazy import lazy_exports

if TYPE_CHECKING:
    from grasp_type_bench.learning.dataset import (
        DATASET_SCHEMA_VERSION,
        NO_TYPE,
        GraspDataset,
        compose_training_set,
        load_dataset,
    )
    from grasp_type_bench.learning.errors import (
        DatasetError,
        InsufficientDataError,
        LearningError,
        ModelFileError,
        ModelNotFoundError,
        ProtocolMismatchError,
    )
    from grasp_type_bench.learning.evaluation import (
        PAPER_SCORES,
        ClassifierScores,
        EvaluationResult,
        evaluate_classifiers,
        format_evaluation,
    )
    from grasp_type_bench.learning.inference import (
        InferenceConfig,
        InferenceResult,
        MapPlan,
        infer_grasp,
        infer_type,
        objective,
        theta_bounds,
    )
    from grasp_type_bench.learning.models import GraspModelConfig, TypeGraspModel
    from grasp_type_bench.learning.serialization import (
        MODEL_SCHEMA_VERSION,
        load_models,
        save_models,
    )
    from grasp_type_bench.learning.training import TrainedModels, train_models

_EXPORTS: dict[str, str] = {
    "DATASET_SCHEMA_VERSION": "dataset",
    "NO_TYPE": "dataset",
    "GraspDataset": "dataset",
    "compose_training_set": "dataset",
    "load_dataset": "dataset",
    "DatasetError": "errors",
    "InsufficientDataError": "errors",
    "LearningError": "errors",
    "ModelFileError": "errors",
    "ModelNotFoundError": "errors",
    "ProtocolMismatchError": "errors",
    "PAPER_SCORES": "evaluation",
    "ClassifierScores": "evaluation",
    "EvaluationResult": "evaluation",
    "evaluate_classifiers": "evaluation",
    "format_evaluation": "evaluation",
    "InferenceConfig": "inference",
    "InferenceResult": "inference",
    "MapPlan": "inference",
    "infer_grasp": "inference",
    "infer_type": "inference",
    "objective": "inference",
    "theta_bounds": "inference",
    "GraspModelConfig": "models",
    "TypeGraspModel": "models",
    "MODEL_SCHEMA_VERSION": "serialization",
    "load_models": "serialization",
    "save_models": "serialization",
    "TrainedModels": "training",
    "train_models": "training",
}

__all__ = [
    "DATASET_SCHEMA_VERSION",
    "MODEL_SCHEMA_VERSION",
    "NO_TYPE",
    "PAPER_SCORES",
    "ClassifierScores",
    "DatasetError",
    "EvaluationResult",
    "GraspDataset",
    "GraspModelConfig",
    "InferenceConfig",
    "InferenceResult",
    "InsufficientDataError",
    "LearningError",
    "MapPlan",
    "ModelFileError",
    "ModelNotFoundError",
    "ProtocolMismatchError",
    "TrainedModels",
    "TypeGraspModel",
    "compose_training_set",
    "evaluate_classifiers",
    "format_evaluation",
    "infer_grasp",
    "infer_type",
    "load_dataset",
    "load_models",
    "objective",
    "save_models",
    "theta_bounds",
    "train_models",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
