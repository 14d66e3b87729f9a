"""Errors raised by the learning stage (datasets, models, model files, inference)."""

from __future__ import annotations

from grasp_type_bench.errors import AssetNotFoundError, GraspTypeBenchError, ProtocolMismatchError

__all__ = [
    "DatasetError",
    "InsufficientDataError",
    "LearningError",
    "ModelFileError",
    "ModelNotFoundError",
    "ProtocolMismatchError",
]


class LearningError(GraspTypeBenchError):
    """Base class of the learning stage's errors."""


class DatasetError(LearningError, ValueError):
    """A grasp dataset is malformed: wrong shapes, missing arrays, wrong schema."""


class InsufficientDataError(LearningError, ValueError):
    """Not enough successes or failures of a grasp type to compose the training set."""


class ModelFileError(LearningError, ValueError):
    """A model file cannot be read: not a model file, or another schema version."""


class ModelNotFoundError(LearningError, AssetNotFoundError):
    """No model file at the given path (or no bundled model in ``assets/models``)."""
