"""Plans are bit-identical under another BLAS kernel (another CPU).

OpenBLAS picks its kernels by CPU (SkylakeX, Haswell, Sandybridge, ...; ``OPENBLAS_CORETYPE``
forces one), and they round differently. Perception, the PCA features, the GMM prior, MAP
inference (TNC) and the oracle's sampling avoid BLAS (``grasp_type_bench._linalg``), so every
planner's plan and diagnostics, and MAP results from random starts, must have the same bits
under the default kernel and another one (docs/performance.md, "BLAS kernels"). The child also
reports a BLAS product, which must differ between the kernels: the comparison would prove
nothing if the kernel had not changed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

from grasp_type_bench._linalg import runnable_blas_kernels

_SCRIPT = r"""
import hashlib, json
import gymnasium as gym
import numpy as np
from threadpoolctl import threadpool_info
import grasp_type_bench  # noqa: F401 (registers the envs)
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners import make_planner

def bits(value):
    if isinstance(value, dict):
        return {k: bits(v) for k, v in value.items() if k not in ("model", "planning_time_s")}
    if isinstance(value, (list, tuple)):
        return [bits(v) for v in value]
    if isinstance(value, np.ndarray):
        return np.ascontiguousarray(value, dtype=np.float64).tobytes().hex()
    return value.hex() if isinstance(value, float) else value

env = gym.make("GraspType-v0", object_ids=["builtin/chips_can"], privileged=True)
planners = {
    "type-aware": make_planner("type-aware"),
    "type-free": make_planner("type-free"),
    "heuristic": make_planner("heuristic"),
    "oracle": make_planner("oracle", k=2, candidates=24),
}
plans = {}
for seed in range(1, 7):
    obs, info = env.reset(seed=seed)
    for name, planner in planners.items():
        for gtype in (GraspType.PRECISION, GraspType.POWER):
            if name == "oracle" and (gtype is GraspType.PRECISION or seed > 2):
                continue  # two oracle plans keep the test short
            planner.reset(seed=seed)
            extra = {"privileged": info["privileged"]} if name == "oracle" else {}
            plan = planner.plan(obs, gtype, **extra)
            plans[f"{seed}/{name}/{gtype.label}"] = bits(
                {"action": plan.to_action(), "score": plan.score, **plan.diagnostics}
            )
# MAP alone, from random starts: the plans above are on a 1e-4 grid, which hides most of an
# optimiser's round-off (L-BFGS-B, whose BLAS calls round by kernel, ends elsewhere on nearly all)
from grasp_type_bench.learning.inference import InferenceConfig, infer_type
models = planners["type-aware"].models
rng = np.random.default_rng(0)
config = InferenceConfig(trust_position=0.03, trust_rotation=0.25)
for i, model in enumerate([*models.type_models.values(), models.type_free] * 4):
    o = rng.normal(size=15) * np.sqrt(models.pca.explained_variance)
    spread = np.sqrt(np.diagonal(model.gmm_covariances[0]))
    result = infer_type(model, o, model.gmm_means[0] + rng.normal(size=14) * spread, config)
    plans[f"map/{i}"] = bits([result.theta, result.objective, result.n_iterations])
# perception's box fits on synthetic clouds: their input-dependent round-off (a scanned
# cylinder's box differed in the last bits under SkylakeX while numpy.linalg.norm, which calls
# BLAS ddot, was used) shows on few real observations
from grasp_type_bench.perception.frame import object_frame, oriented_box
from grasp_type_bench.perception.table_box import table_aligned_box
rng = np.random.default_rng(3)
for i in range(40):
    angle, z = rng.uniform(0, 2 * np.pi, 600), rng.uniform(0.0, 0.2, 600)
    cloud = np.stack([0.04 * np.cos(angle), 0.04 * np.sin(angle), z], axis=1)
    cloud = cloud + rng.normal(0.0, 1e-3, cloud.shape) + [0.6, 0.0, 0.75]
    tilt = np.array([*rng.normal(0.0, 0.01, 2), 1.0])
    plane = np.append(tilt / np.sqrt(np.sum(tilt * tilt)), -0.75)
    toward = rng.normal(size=3)
    box = table_aligned_box(cloud, plane, toward)
    frame = object_frame(cloud, toward)
    fitted = oriented_box(cloud, frame)
    fits = [box.center, box.extents, box.rotation, fitted.center, fitted.rotation]
    plans[f"box/{i}"] = bits(fits)
# BLAS products the kernels round differently: a matrix product (Sandybridge against Haswell)
# and dot products of short vectors, as numpy.linalg.norm computes them (SkylakeX)
a = np.random.default_rng(0).normal(size=(64, 64))
b = np.random.default_rng(1).normal(size=(2000, 3))
probe = np.concatenate([(a @ a).ravel(), [np.linalg.norm(v) for v in b]])
print(json.dumps({
    "kernel": sorted({i.get("architecture") for i in threadpool_info()} - {None}),
    "blas_product": hashlib.sha256(probe.tobytes()).hexdigest(),
    "plans": plans,
}))
"""


def _run(coretype: str | None) -> dict:
    env = dict(os.environ)
    env.pop("OPENBLAS_CORETYPE", None)
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    proc = subprocess.run(
        [sys.executable, "-c", _SCRIPT], capture_output=True, text=True, env=env, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_plans_do_not_depend_on_the_blas_kernel() -> None:
    # every other kernel this CPU runs (SkylakeX, Haswell, Sandybridge): they round differently,
    # even in a 3-entry dot product (SkylakeX against Haswell)
    default = _run(None)  # the kernel OpenBLAS chooses for this CPU
    others = [k for k in runnable_blas_kernels() if k not in default["kernel"]]
    assert others, f"this CPU runs no OpenBLAS kernel other than {default['kernel']}"
    assert len(default["plans"]) == 6 * 6 + 2 + 12 + 40
    for other in others:
        forced = _run(other)
        assert forced["kernel"] == [other]
        assert forced["blas_product"] != default["blas_product"], other  # it rounds differently
        for key, plan in default["plans"].items():
            assert forced["plans"][key] == plan, (other, key)
