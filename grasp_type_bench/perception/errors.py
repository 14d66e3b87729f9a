"""Errors raised by the perception stage.

Each subclasses one of the package-wide classes in :mod:`grasp_type_bench.errors`, so callers can
catch either the specific error or the general family (``SegmentationError``, ``ConfigError``).
"""

from __future__ import annotations

from grasp_type_bench.errors import ConfigError, GraspTypeBenchError, SegmentationError

__all__ = [
    "EmptySegmentationError",
    "PCAFileError",
    "PerceptionInputError",
    "TablePlaneNotFoundError",
]


class PerceptionInputError(ConfigError):
    """An array handed to the perception stage has the wrong shape, dtype or non-finite values."""


class TablePlaneNotFoundError(SegmentationError):
    """RANSAC found no table plane: too few points in the workspace, or no near-horizontal plane."""


class EmptySegmentationError(SegmentationError):
    """Too few points above the table in the workspace: the object is out of view or occluded."""


class PCAFileError(GraspTypeBenchError, ValueError):
    """A saved VoxelPCA file is unreadable, lacks arrays or has another schema version."""
