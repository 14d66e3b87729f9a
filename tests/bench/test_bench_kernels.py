"""A benchmark run gives the same records, bit for bit, under every BLAS kernel this CPU runs.

OpenBLAS picks its kernels by CPU (SkylakeX, Haswell, Sandybridge; ``OPENBLAS_CORETYPE`` forces
one) and they round differently, so results that used BLAS would depend on the machine that ran
them (docs/performance.md, "BLAS kernels"). ``tools/blas_kernels.py --strict`` runs the bench
under the default kernel and under each kernel this CPU can run, and fails when any record field
(planner diagnostics included) or table differs: here on ``smoke-lift`` (24 trials, the four
built-in planners, lifts among them).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from grasp_type_bench._linalg import runnable_blas_kernels

_TOOL = Path(__file__).resolve().parents[2] / "tools" / "blas_kernels.py"


def test_smoke_lift_records_are_identical_under_every_blas_kernel() -> None:
    argv = [sys.executable, str(_TOOL), "--protocol", "smoke-lift", "--workers", "2"]
    argv += ["--planners", "type-aware,type-free,heuristic,oracle", "--strict"]
    proc = subprocess.run(argv, capture_output=True, text=True, env=dict(os.environ), timeout=900)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    compared = re.findall(r"^default kernel against OPENBLAS_CORETYPE=(\w+)$", out, re.M)
    assert compared == runnable_blas_kernels()
    verdicts = re.findall(r"^(\d+) of (\d+) records differ.*tables differing: none$", out, re.M)
    assert verdicts == [("0", "24")] * len(compared), out[-4000:]
