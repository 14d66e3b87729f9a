"""One exception hierarchy for the whole package.

Every error a user can cause derives from :class:`GraspTypeBenchError`. Messages say what was
wrong, the value received and what is valid. Stage-specific errors live next to their stage
(``objects/errors.py`` …) and subclass one of these.
"""

from __future__ import annotations

__all__ = [
    "AssetNotFoundError",
    "ConfigError",
    "GraspTypeBenchError",
    "InvalidActionError",
    "ModelCompileError",
    "SegmentationError",
]


class GraspTypeBenchError(Exception):
    """Base class of every error raised on purpose by grasp-type-bench."""


class ConfigError(GraspTypeBenchError, ValueError):
    """A configuration value (keyword argument, protocol field, CLI flag) is invalid."""


class InvalidActionError(GraspTypeBenchError, ValueError):
    """An env action is malformed: wrong shape, non-finite or out of range."""


class AssetNotFoundError(GraspTypeBenchError, FileNotFoundError):
    """A shipped asset, dataset root or dataset object could not be found."""


class ModelCompileError(GraspTypeBenchError, RuntimeError):
    """MuJoCo refused to compile a composed scene."""


class SegmentationError(GraspTypeBenchError, RuntimeError):
    """The object could not be segmented from a depth image (out of view, occluded)."""
