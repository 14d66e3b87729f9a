"""Shared test setup: headless rendering, one BLAS thread, a private cache, quiet IK logs."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
logging.getLogger("absl").setLevel(logging.ERROR)


def pytest_configure(config: pytest.Config) -> None:
    # One cache for the whole run (decompositions are expensive): under pytest's base temp dir
    # unless the caller set one (CI may keep it between steps).
    if "GRASP_TYPE_BENCH_CACHE" not in os.environ:
        base = Path(config.rootpath) / ".cache" / "test-cache"
        base.mkdir(parents=True, exist_ok=True)
        os.environ["GRASP_TYPE_BENCH_CACHE"] = str(base)


@pytest.fixture(scope="session")
def ycb_root() -> Path:
    """The YCB data root from ``$GRASP_TYPE_BENCH_YCB``; skips when unset or missing."""
    root = os.environ.get("GRASP_TYPE_BENCH_YCB")
    if not root:
        pytest.skip("GRASP_TYPE_BENCH_YCB is not set (CI sets it, see .ci/run)")
    path = Path(root)
    if not path.is_dir():
        pytest.skip(f"GRASP_TYPE_BENCH_YCB={root} is not a directory")
    return path


@pytest.fixture(scope="session")
def source_tree() -> Path | None:
    """The tree the YCB data root sits in (``$GRASP_TYPE_BENCH_YCB`` = ``TREE/assets/ycb``), which
    also holds the original robot facts (``assets/robots``) and the paper's source (``papers``);
    None when the variable is unset or that layout is not there. Tests that compare with those
    originals skip their comparison without it."""
    root = os.environ.get("GRASP_TYPE_BENCH_YCB")
    if not root:
        return None
    tree = Path(root).resolve().parents[1]
    return tree if (tree / "assets" / "robots").is_dir() else None
