"""Plans do not depend on the memory order of a model's arrays.

The same arrays in Fortran order take other BLAS code paths (float round-off at the 1e-15
level, which MAP inference and the simulation amplify); models load in C order, so a model
stored in Fortran order must plan exactly as the bundled one. (Whether results depend on the
CPU's BLAS kernel is measured by ``tools/blas_kernels.py``; see docs/performance.md.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from learning_scene import box_observation

from grasp_type_bench.learning.planner import default_model_path
from grasp_type_bench.planners import make_planner


def test_a_model_stored_in_fortran_order_plans_as_the_bundled_one(tmp_path: Path) -> None:
    fortran = tmp_path / "fortran.npz"
    with np.load(default_model_path(), allow_pickle=False) as data:
        arrays = {k: np.asfortranarray(data[k]) if data[k].ndim > 1 else data[k] for k in data}
    assert any(a.ndim > 1 and not a.flags.c_contiguous for a in arrays.values())
    np.savez_compressed(fortran, **arrays)
    observation = box_observation()
    for name in ("type-aware", "type-free"):
        bundled = make_planner(name).plan(observation, None if name == "type-aware" else 0)
        other = make_planner(name, model_path=str(fortran)).plan(
            observation, None if name == "type-aware" else 0
        )
        np.testing.assert_array_equal(other.palm_pose, bundled.palm_pose)
        np.testing.assert_array_equal(other.preshape, bundled.preshape)
        assert other.grasp_type is bundled.grasp_type
