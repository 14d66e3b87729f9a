"""Scripted placements and actions from an env's true object pose: re-exported from the one
scripted module, :mod:`grasp_type_bench.sim.scripted` (kept so that this import path works)."""

from __future__ import annotations

from grasp_type_bench.sim.scripted import power_side_action, upright_pose, world_bounds

__all__ = ["power_side_action", "upright_pose", "world_bounds"]
