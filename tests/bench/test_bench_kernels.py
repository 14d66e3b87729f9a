"""A benchmark run gives the same records, bit for bit, under every BLAS kernel this CPU runs.

OpenBLAS picks its kernels by CPU (SkylakeX, Haswell, Sandybridge; ``OPENBLAS_CORETYPE`` forces
one) and they round differently, so results that used BLAS would depend on the machine that ran
them (docs/performance.md, "BLAS kernels"). ``tools/blas_kernels.py --strict`` runs the bench
under the default kernel and under each kernel this CPU can run, and fails when any record field
(planner diagnostics included) or table differs.

Measured against earlier code on an AVX-512 CPU (default kernel SkylakeX): with L-BFGS-B and
BLAS in perception (commit e5f2d92) 12 of 24 ``smoke-lift`` records and 30 of 40 chips-can
records differed under Haswell; with ``numpy.linalg.norm`` the only BLAS call left (fda3feb),
0 of 24 and 4 of 40 (the chips can's perceived box). Hence both cases here.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from grasp_type_bench._linalg import runnable_blas_kernels

_TOOL = Path(__file__).resolve().parents[2] / "tools" / "blas_kernels.py"


def _compare(protocol: str, objects: str, n: int) -> None:
    argv = [sys.executable, str(_TOOL), "--protocol", protocol, "--workers", "2", "--strict"]
    argv += ["--planners", "type-aware,type-free,heuristic,oracle"]
    if objects:
        argv += ["--objects", objects]
    proc = subprocess.run(argv, capture_output=True, text=True, env=dict(os.environ), timeout=900)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    compared = re.findall(r"^default kernel against OPENBLAS_CORETYPE=(\w+)$", out, re.M)
    assert compared == runnable_blas_kernels()
    verdicts = re.findall(r"^(\d+) of (\d+) records differ.*tables differing: none$", out, re.M)
    assert verdicts == [("0", str(n))] * len(compared), out[-4000:]


def test_smoke_lift_records_are_identical_under_every_blas_kernel() -> None:
    _compare("smoke-lift", "", 24)  # 24 trials, the four built-in planners, lifts among them


def test_chips_can_records_are_identical_under_every_blas_kernel(ycb_root: Path) -> None:
    _compare("paper", "001_chips_can", 40)  # 5 poses x 2 types x 4 planners, YCB
