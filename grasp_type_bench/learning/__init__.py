"""Learning: grasp datasets, the type-aware and type-free grasp models, MAP grasp inference and
the learned planners (Lu & Hermans 2019, Sec. III). See ``docs/learning.md``.

The planners (``type-aware``, ``type-free``) live in :mod:`grasp_type_bench.learning.planner`
and are registered when the planner registry first looks up names; import that module directly
to use the classes.
"""

from __future__ import annotations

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
from grasp_type_bench.learning.serialization import MODEL_SCHEMA_VERSION, load_models, save_models
from grasp_type_bench.learning.training import TrainedModels, train_models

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
