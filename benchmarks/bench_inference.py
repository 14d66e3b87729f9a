"""MAP grasp inference time per plan, both grasp types together, on one core.

Target (issue 7): under 100 ms per plan for both types (the paper calls its planner real-time).
Inference only: perception and the heuristic initialisation are timed in their own benchmarks.

Usage::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_inference.py \
        [--model assets/models/grasp_model.npz] [--plans 200] [--seed 0]

Without ``--model`` it trains the paper's models (k = 20, 120 grasps) on a synthetic data set whose
labels follow a known logistic model (tests/learning/learning_synth.py), so the GMM priors are as
ill-conditioned as the real ones (20 successes in 14-D, 4 full-covariance components).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "LP_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, before numpy is imported

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "learning"))


def _problems(models, n: int, seed: int):
    """(features, theta0) pairs: features of random rows, theta0 a perturbed training grasp."""
    from learning_synth import synthetic_dataset, synthetic_thetas

    ds = synthetic_dataset(n_per_type=150, seed=seed + 1)
    feats = ds.features if ds.features is not None else models.features(ds)
    rng = np.random.default_rng(seed)
    rows = rng.integers(len(ds), size=n)
    theta0 = ds.theta[rows].copy()
    theta0[:, :3] += rng.normal(0.0, 0.02, size=(n, 3))  # the heuristic's 2 cm position noise
    theta0[:, 3:6] += rng.normal(0.0, 0.1, size=(n, 3))
    theta0[:, 6:] = synthetic_thetas(rng, n)[:, 6:]
    return feats[rng.integers(len(ds), size=n)], theta0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", help="model file; default: train on synthetic data")
    parser.add_argument("--plans", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--end-to-end",
        action="store_true",
        help="also time TypeAwarePlanner.plan on a MuJoCo render of a box (perception included)",
    )
    args = parser.parse_args()

    from learning_synth import synthetic_dataset

    from grasp_type_bench.learning import infer_grasp, load_models, train_models

    if args.model:
        models = load_models(args.model)
        source = args.model
    else:
        models = train_models(synthetic_dataset(n_per_type=150, seed=args.seed))
        source = "synthetic data set (k = 20, 120 training grasps)"
    feats, theta0 = _problems(models, args.plans, args.seed)
    infer_grasp(models.type_models, feats[0], theta0[0])  # warm-up (imports, caches)
    times, iters, gain = [], [], []
    for f, t0 in zip(feats, theta0, strict=True):
        start = time.perf_counter()
        plan = infer_grasp(models.type_models, f, t0)
        times.append(time.perf_counter() - start)
        iters.append(sum(r.n_iterations for r in plan.per_type.values()))
        gain.append(plan.best.success_probability - plan.best.success_probability_init)
    ms = 1e3 * np.asarray(times)
    print(f"model: {source}")
    print(
        f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    print(f"plans: {len(ms)} (both types per plan, one thread)")
    print(
        f"time per plan [ms]: median {np.median(ms):.1f}, mean {ms.mean():.1f}, "
        f"p90 {np.percentile(ms, 90):.1f}, max {ms.max():.1f}"
    )
    it = np.asarray(iters)
    print(f"L-BFGS-B iterations per plan (both types): median {np.median(it):.0f}, max {it.max()}")
    print(f"success-probability change of the chosen type: median {np.median(gain):+.3f}")
    print(f"target < 100 ms per plan: {'met' if np.median(ms) < 100 else 'NOT met'} (median)")
    if args.end_to_end:
        _end_to_end(args)
    return 0


def _end_to_end(args: argparse.Namespace) -> None:
    """Planner wall time from the depth image: perception + heuristic start + MAP, both types."""
    import tempfile

    from learning_scene import box_observation
    from learning_synth import synthetic_dataset

    from grasp_type_bench.learning import save_models, train_models
    from grasp_type_bench.learning.planner import TypeAwarePlanner

    os.environ.setdefault("MUJOCO_GL", "egl")
    with tempfile.TemporaryDirectory() as tmp:
        if args.model:
            path = Path(args.model)
        else:
            grid_models = train_models(
                synthetic_dataset(n_per_type=150, seed=args.seed, grids=True)
            )
            path = save_models(grid_models, Path(tmp) / "model.npz")
        planner = TypeAwarePlanner(model_path=str(path))
        obs = [box_observation(yaw=y) for y in np.linspace(0.0, 1.5, 5)]
        planner.plan(obs[0])  # warm-up
        times = []
        for _ in range(4):
            for o in obs:
                plan = planner.plan(o)
                times.append(plan.planning_time_s)
    ms = 1e3 * np.asarray(times)
    print(
        f"end to end (depth -> GraspPlan, {len(ms)} plans, 5 box poses) [ms]: "
        f"median {np.median(ms):.1f}, p90 {np.percentile(ms, 90):.1f}, max {ms.max():.1f}"
    )


if __name__ == "__main__":
    raise SystemExit(main())
