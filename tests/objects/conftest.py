"""Fixtures of the objects tests: the YCB data root and cheap CoACD parameters.

Scene tests load objects through the default cache ($GRASP_TYPE_BENCH_CACHE or the user cache
dir) like users do, so a second run is warm; cache-mechanics tests use a temporary cache.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from objects_helpers import CHEAP

from grasp_type_bench.objects import CoacdParams
from grasp_type_bench.paths import ENV_YCB


@pytest.fixture(scope="session")
def ycb_root() -> Path:
    """The YCB data root from $GRASP_TYPE_BENCH_YCB; skips the test when it is unset."""
    value = os.environ.get(ENV_YCB)
    if not value:
        pytest.skip(f"needs the YCB data root: export {ENV_YCB}=/path/to/ycb")
    path = Path(value)
    if not path.is_dir():
        pytest.skip(f"${ENV_YCB}={value} is not a directory")
    return path


@pytest.fixture()
def cheap() -> CoacdParams:
    """Cheap decomposition parameters (cache tests)."""
    return CHEAP
