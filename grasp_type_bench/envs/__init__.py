"""Gymnasium environments: ``GraspType-v0`` (hand on the LBR4 arm) and ``GraspTypeFloating-v0``."""

from __future__ import annotations

import gymnasium as gym

from grasp_type_bench.envs.wrappers import FlatGraspAction

__all__ = ["ENV_IDS", "FlatGraspAction", "register_envs"]

ENV_IDS = ("GraspType-v0", "GraspTypeFloating-v0")


def register_envs() -> None:
    """Register the env ids (idempotent). Called on ``import grasp_type_bench``."""
    entry = "grasp_type_bench.envs.grasp_type_env:GraspTypeEnv"
    if "GraspType-v0" not in gym.registry:
        gym.register(id="GraspType-v0", entry_point=entry)
    if "GraspTypeFloating-v0" not in gym.registry:
        gym.register(id="GraspTypeFloating-v0", entry_point=entry, kwargs={"arm": False})
