"""The arm IK gives bit-identical solutions under another BLAS kernel (another CPU).

The 7-DoF arm is redundant: a round-off difference in one damped-least-squares step moves the
converged solution along the null space (with numpy/LAPACK steps, 64 reachable targets differed
by up to 1.5e-2 rad between OpenBLAS's SkylakeX and Haswell kernels). The solver uses MuJoCo's
own linear algebra, so forcing another OpenBLAS kernel must not change a bit.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from grasp_type_bench._linalg import runnable_blas_kernels

_SCRIPT = r"""
import json, sys
import numpy as np
from grasp_type_bench.sim.ik import ArmIK
from grasp_type_bench.sim.scene import build_model

ik = ArmIK(build_model(arm=True))
rng = np.random.default_rng(0)
out = []
for _ in range(40):
    pos = np.array([0.65, 0.0, 0.85]) + rng.uniform(-0.15, 0.15, 3)
    quat = rng.normal(size=4)
    sol = ik.solve(pos, quat)  # normalised inside (with MuJoCo, not BLAS)
    out.append([sol.qpos.tobytes().hex(), sol.success])
print(json.dumps(out))
"""


def _solve(coretype: str | None) -> list:
    env = dict(os.environ)
    env.pop("OPENBLAS_CORETYPE", None)
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    proc = subprocess.run(
        [sys.executable, "-c", _SCRIPT], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_ik_solutions_do_not_depend_on_the_blas_kernel() -> None:
    default = _solve(None)
    assert sum(ok for _, ok in default) >= 10  # reachable targets among them
    assert np.isfinite(np.frombuffer(bytes.fromhex(default[0][0]))).all()
    # every kernel this CPU runs (the default one among them, which changes nothing)
    for kernel in runnable_blas_kernels():
        assert _solve(kernel) == default, kernel
