"""Shared helpers for env tests: upright placement and scripted actions from the true pose."""

from __future__ import annotations

from grasp_type_bench.sim.scripted import power_side_action, upright_pose, world_bounds

__all__ = ["FAST_OBJECTS", "power_side_action", "upright_pose", "world_bounds"]

#: A small built-in object set that keeps env tests fast.
FAST_OBJECTS = ["builtin/mustard_bottle", "builtin/chips_can"]
