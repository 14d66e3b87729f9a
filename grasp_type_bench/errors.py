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
    "ObjectSettleError",
    "ProtocolMismatchError",
    "SegmentationError",
]


class GraspTypeBenchError(Exception):
    """Base class of every error raised on purpose by grasp-type-bench."""


class ConfigError(GraspTypeBenchError, ValueError):
    """A configuration value (keyword argument, protocol field, CLI flag) is invalid."""


class ProtocolMismatchError(ConfigError):
    """Results, a model or a planner belong to another protocol than the one they are used with
    (a results directory of another benchmark protocol, a model trained under other env
    settings); they are refused, never merged. The one class of this error: the bench and the
    learning stage re-export it, so catching it catches both."""


class InvalidActionError(GraspTypeBenchError, ValueError):
    """An env action is malformed: wrong shape, non-finite or out of range."""


class AssetNotFoundError(GraspTypeBenchError, FileNotFoundError):
    """A shipped asset, dataset root or dataset object could not be found."""


class ModelCompileError(GraspTypeBenchError, RuntimeError):
    """MuJoCo refused to compile a composed scene."""


class SegmentationError(GraspTypeBenchError, RuntimeError):
    """The object could not be segmented from a depth image (out of view, occluded)."""


class ObjectSettleError(GraspTypeBenchError, RuntimeError):
    """An object placed by ``reset`` did not come to rest on the table.

    Attributes:
        object_id: The object's id.
        physics: Name of the physics protocol it was simulated under.
        placements: Placements tried.
        problem: What went wrong with the last one (e.g. ``"it left the table"``).
    """

    def __init__(self, object_id: str, physics: str, placements: int, problem: str) -> None:
        super().__init__(
            f"object {object_id!r} did not come to rest on the table under physics protocol "
            f"{physics!r} after {placements} placement(s): {problem}"
        )
        self.object_id = object_id
        self.physics = physics
        self.placements = placements
        self.problem = problem

    def __reduce__(self) -> tuple[type, tuple[str, str, int, str]]:  # picklable across workers
        return (type(self), (self.object_id, self.physics, self.placements, self.problem))
