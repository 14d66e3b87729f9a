"""Env throughput: grasp trials per second per core, and the env's overhead over bare physics.

For GraspType-v0 (arm) and GraspTypeFloating-v0 (floating hand), on the built-in chips can (one
convex geom, primitive-like) and on the CoACD-decomposed YCB 006 mustard bottle and 019 pitcher
(needs ``GRASP_TYPE_BENCH_YCB``), each trial is one ``reset`` (object standing upright at a random
spot of a 10 x 20 cm patch, settle, park, depth render) plus one ``step`` with a scripted power side
grasp computed from the true pose (``grasp_type_bench.sim.scripted``, as in the env tests),
which reaches the close and lift phases.

Reported per configuration (best of ``--repeats`` blocks of ``--trials`` trials):

* trials/s on one core = 1 / mean(reset + step wall time), and trials per CPU-second of this
  process (less sensitive to other jobs on a shared machine); the scripted action (the stand-in
  for a planner) is computed between the two calls and not timed;
* overhead = trial wall time / time spent inside ``mujoco.mj_step`` during that trial (the bare
  physics cost of the same steps; everything else is IK, control, contacts, rendering, Python),
  for ``reset`` + ``step`` together and for ``step`` alone (the issue's trial: one step is one
  full grasp trial; ``reset`` adds the settling, the parking and the depth render);
* outcomes of the trials (failure reasons), so a fast-but-failing grasp is visible.

Then a cProfile of one block on the arm with the decomposed mustard bottle (top 10 cumulative).

    OMP_NUM_THREADS=1 MUJOCO_GL=egl GRASP_TYPE_BENCH_YCB=/path/to/ycb \\
        .venv/bin/python benchmarks/bench_env.py [--trials 10] [--repeats 3] [--json out.json]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: before numpy is imported
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import collections  # noqa: E402
import contextlib  # noqa: E402
import cProfile  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import pstats  # noqa: E402
import time  # noqa: E402
from typing import Any  # noqa: E402

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import grasp_type_bench  # noqa: E402, F401  (registers the envs)
from grasp_type_bench.configs import coerce_config  # noqa: E402
from grasp_type_bench.sim.executor import TrialConfig  # noqa: E402
from grasp_type_bench.sim.scripted import power_side_action, upright_pose  # noqa: E402

#: Object positions [m]: where the scripted side grasp is reachable for every object.
PATCH = ((0.58, 0.64), (-0.05, 0.05))


class StepTimer:
    """Wraps ``mujoco.mj_step`` to add up the time spent inside it (and the steps taken)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.steps = 0
        self._orig = mujoco.mj_step

    def __enter__(self) -> StepTimer:
        orig = self._orig

        def timed(m: Any, d: Any, nstep: int = 1) -> None:
            t0 = time.perf_counter()
            orig(m, d, nstep)
            self.seconds += time.perf_counter() - t0
            self.steps += nstep

        mujoco.mj_step = timed
        return self

    def __exit__(self, *exc: object) -> None:
        mujoco.mj_step = self._orig


def run_block(
    env: Any, object_id: str, trials: int, seed: int, timed: bool = True
) -> dict[str, Any]:
    """``trials`` reset + step pairs; wall and physics time, steps and outcomes."""
    rng = np.random.default_rng(seed)
    wall = reset_s = cpu = step_wall = step_physics = 0.0
    outcomes: collections.Counter[str] = collections.Counter()
    timer = StepTimer()
    with timer if timed else contextlib.nullcontext():
        for k in range(trials):
            xy = (float(rng.uniform(*PATCH[0])), float(rng.uniform(*PATCH[1])))
            options = {"object": object_id, "pose": upright_pose(env, object_id, xy)}
            c0 = time.process_time()
            t0 = time.perf_counter()
            _obs, info = env.reset(seed=seed + k, options=options)
            t1 = time.perf_counter()
            c1 = time.process_time()
            action = power_side_action(env, info)  # the "planner": not timed
            physics_before = timer.seconds
            c2 = time.process_time()
            t2 = time.perf_counter()
            _obs, _r, _term, _trunc, out = env.step(action)
            t3 = time.perf_counter()
            cpu += (c1 - c0) + (time.process_time() - c2)
            step_wall += t3 - t2
            step_physics += timer.seconds - physics_before
            wall += (t1 - t0) + (t3 - t2)
            reset_s += t1 - t0
            outcomes[out["failure_reason"]] += 1
    return {
        "trial_ms": 1000 * wall / trials,
        "trial_cpu_ms": 1000 * cpu / trials,
        "reset_ms": 1000 * reset_s / trials,
        "steps_per_trial": timer.steps / trials,
        "physics_ms": 1000 * timer.seconds / trials,
        "overhead": wall / timer.seconds if timed else float("nan"),
        "step_overhead": step_wall / step_physics if timed else float("nan"),
        "outcomes": dict(outcomes),
    }


def bench(
    env_id: str,
    object_id: str,
    trials: int,
    repeats: int,
    trial: TrialConfig,
    final_observation: str = "render",
    physics: Any = "v1",
) -> dict[str, Any]:
    env = gym.make(
        env_id,
        object_ids=[object_id],
        trial=trial,
        final_observation=final_observation,
        physics=physics,
    )
    try:
        run_block(env, object_id, 1, seed=999)  # warm-up: compile, GL context, caches
        blocks = [run_block(env, object_id, trials, seed=100 * r) for r in range(repeats)]
    finally:
        env.close()
    best = min(blocks, key=lambda b: b["trial_ms"])
    outcomes: collections.Counter[str] = collections.Counter()
    for b in blocks:
        outcomes.update(b["outcomes"])
    return {
        "env": env_id,
        "object": object_id,
        **{k: v for k, v in best.items() if k != "outcomes"},
        "trials_per_s": 1000.0 / best["trial_ms"],
        "trials_per_cpu_s": 1000.0 / min(b["trial_cpu_ms"] for b in blocks),
        "min_overhead": min(b["overhead"] for b in blocks),
        "min_step_overhead": min(b["step_overhead"] for b in blocks),
        "outcomes": dict(outcomes),
    }


def profile(env_id: str, object_id: str, trials: int, trial: TrialConfig) -> str:
    env = gym.make(env_id, object_ids=[object_id], trial=trial)
    try:
        run_block(env, object_id, 1, seed=999)
        prof = cProfile.Profile()
        prof.enable()
        run_block(env, object_id, trials, seed=0, timed=False)  # no mj_step wrapper in the profile
        prof.disable()
    finally:
        env.close()
    out = io.StringIO()
    stats = pstats.Stats(prof, stream=out)
    # project and MuJoCo functions only (the Gymnasium wrapper layers add nothing measurable)
    stats.sort_stats("cumulative").print_stats(r"grasp_type_bench|mujoco", 10)
    stats.sort_stats("tottime").print_stats(10)
    return out.getvalue()


def _physics_arg(text: str | None) -> Any:
    """--physics: None (the default), a protocol name, or JSON fields."""
    if text is None:
        return "v1"
    return json.loads(text) if text.lstrip().startswith("{") else text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=10, help="trials per block")
    parser.add_argument("--repeats", type=int, default=3, help="blocks; the best is reported")
    parser.add_argument("--no-profile", action="store_true", help="skip the cProfile run")
    parser.add_argument("--json", default=None, help="also write the rows to this JSON file")
    parser.add_argument(
        "--trial",
        default=None,
        help="what-if: TrialConfig fields as JSON, nested for the closing controller, e.g. "
        '\'{"lift_time": 0.6, "close": {"stall_speed": 0.1}}\' (default: the env\'s)',
    )
    parser.add_argument(
        "--objects", default=None, help="comma-separated object ids (default: all three)"
    )
    parser.add_argument(
        "--physics",
        default=None,
        help="physics protocol: a name (v1, the default, or v0) or, for a what-if, "
        'PhysicsProtocol fields as JSON, e.g. \'{"name": "dt1", "timestep": 0.001}\'',
    )
    parser.add_argument(
        "--final-observation",
        default="render",
        choices=["render", "initial"],
        help="the env's final_observation (render: its default; initial: skip the step's render)",
    )
    args = parser.parse_args()
    trial = coerce_config(TrialConfig, json.loads(args.trial) if args.trial else None, "--trial")
    objects = ["builtin/chips_can"]
    if os.environ.get("GRASP_TYPE_BENCH_YCB"):
        objects += ["006_mustard_bottle", "019_pitcher_base"]
    if args.objects:
        objects = [o.strip() for o in args.objects.split(",") if o.strip()]
    rows = [
        bench(
            env_id,
            oid,
            args.trials,
            args.repeats,
            trial,
            args.final_observation,
            _physics_arg(args.physics),
        )
        for env_id in ("GraspType-v0", "GraspTypeFloating-v0")
        for oid in objects
    ]
    load = os.getloadavg()
    print(
        f"MuJoCo {mujoco.__version__}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}, "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load average "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; best of {args.repeats} x {args.trials} "
        f"trials, one process, one thread; final_observation={args.final_observation!r}; "
        f"physics {args.physics or 'v1'}; "
        f"{trial}\n"
    )
    print(
        "| env | object | trials/s/core (wall) | trials per CPU-s | trial [ms] "
        "| of which reset [ms] | steps/trial "
        "| mj_step time [ms] | overhead reset+step | overhead step | outcomes (all blocks) |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for r in rows:
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(r["outcomes"].items()))
        print(
            f"| {r['env']} | {r['object']} | {r['trials_per_s']:.2f} | "
            f"{r['trials_per_cpu_s']:.2f} | {r['trial_ms']:.0f} | "
            f"{r['reset_ms']:.0f} | {r['steps_per_trial']:.0f} | {r['physics_ms']:.0f} | "
            f"{r['overhead']:.2f}x | {r['step_overhead']:.2f}x | {outcomes} |"
        )
    arm_ycb = [r for r in rows if r["env"] == "GraspType-v0" and not r["object"].startswith("b")]
    if arm_ycb:
        worst_rate = min(r["trials_per_s"] for r in arm_ycb)
        worst_cpu = min(r["trials_per_cpu_s"] for r in arm_ycb)
        worst_over = max(r["overhead"] for r in rows)
        worst_step = max(r["step_overhead"] for r in rows)
        print(
            f"\nTargets: >= 5 trials/s/core with the arm on decomposed YCB: worst "
            f"{worst_rate:.2f} wall, {worst_cpu:.2f} per CPU-s "
            f"({'met' if min(worst_rate, worst_cpu) >= 5 else 'NOT met'}); overhead < 1.2x: "
            f"worst {worst_step:.2f}x for step ({'met' if worst_step < 1.2 else 'NOT met'}), "
            f"{worst_over:.2f}x for reset + step ({'met' if worst_over < 1.2 else 'NOT met'})"
        )
    prof_text = ""
    if not args.no_profile:
        target = "006_mustard_bottle" if "006_mustard_bottle" in objects else objects[0]
        prof_text = profile("GraspType-v0", target, args.trials, trial)
        print(f"\ncProfile of {args.trials} trials, GraspType-v0 on {target}:\n")
        print(prof_text)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(
                {
                    "mujoco": mujoco.__version__,
                    "load_average": load,
                    "rows": rows,
                    "close_config": str(trial.close),
                    "profile": prof_text,
                },
                fh,
                indent=1,
            )


if __name__ == "__main__":
    main()
