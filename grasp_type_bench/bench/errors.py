"""Errors of the benchmark stage: protocols, result stores, runs and reports."""

from __future__ import annotations

from grasp_type_bench.errors import ConfigError, GraspTypeBenchError, ProtocolMismatchError

__all__ = [
    "BenchmarkRunError",
    "PlannerChangedError",
    "ProtocolMismatchError",
    "RecordSchemaError",
    "ResultsNotFoundError",
    "StoreCorruptError",
    "StoreLockedError",
    "UnknownProtocolError",
]


class UnknownProtocolError(ConfigError, KeyError):
    """A protocol name is not in the registry."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class PlannerChangedError(ProtocolMismatchError):
    """A results directory holds a planner's trials under another identity (version, package,
    model or keyword arguments); they are neither reused nor mixed with the new ones."""


class RecordSchemaError(GraspTypeBenchError, ValueError):
    """A trial record does not follow the TrialRecord schema."""


class StoreCorruptError(GraspTypeBenchError, RuntimeError):
    """A results file is damaged somewhere other than a torn last line."""


class StoreLockedError(GraspTypeBenchError, RuntimeError):
    """Another process is writing to the same results directory."""


class BenchmarkRunError(GraspTypeBenchError, RuntimeError):
    """A trial function raised; the run stopped after saving every finished trial."""


class ResultsNotFoundError(GraspTypeBenchError, FileNotFoundError):
    """A results directory has no results file."""
