"""Simulation speed of the full scene: mj_step rate (free motion, grasping) and depth render time.

Scenes: the hand on the LBR4 arm (and the floating hand) with one object on the table, either the
primitive cylinder of the physics experiment (one geom) or the CoACD-decomposed YCB 006 mustard
bottle (needs ``GRASP_TYPE_BENCH_YCB``; decomposed on first use and cached).

* free motion: the arm sways around its home pose (targets updated once per control period) with
  the object resting on the table, no robot contact;
* grasping: after a scripted power side grasp has lifted the object 15 cm (trial executor), the
  hand holds it in the air;
* depth render at 512 x 424 with ``mujoco.Renderer``: the first GL context of this process
  (context creation + first frame), a second context, and the steady-state frame time, with the
  robot parked (as in ``reset``) and with the hand at the object (as after a trial).

Each timing is the best of ``--repeats`` runs (the machine is shared; the load average is printed).

    OMP_NUM_THREADS=1 MUJOCO_GL=egl GRASP_TYPE_BENCH_YCB=/path/to/ycb \\
        .venv/bin/python benchmarks/bench_sim.py [--repeats 3] [--json out.json]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: before numpy is imported
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from typing import Any  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from grasp_type_bench.grasp_types import GraspType  # noqa: E402
from grasp_type_bench.sim import constants as C  # noqa: E402
from grasp_type_bench.sim.camera import DepthCamera  # noqa: E402
from grasp_type_bench.sim.camera_config import CameraConfig  # noqa: E402
from grasp_type_bench.sim.executor import GraspExecutor, TrialConfig  # noqa: E402
from grasp_type_bench.sim.physics import DEFAULT_PHYSICS  # noqa: E402
from grasp_type_bench.sim.primitives import PrimitiveObject  # noqa: E402
from grasp_type_bench.sim.scene import build_model  # noqa: E402
from grasp_type_bench.sim.scripted import side_grasp_pose  # noqa: E402

CHUNK = TrialConfig().substeps(DEFAULT_PHYSICS.timestep)  # steps per control update, as in a trial


def _objects() -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = [
        ("primitive cylinder", PrimitiveObject(kind="cylinder", size=(0.035, 0.1), mass=0.5))
    ]
    if os.environ.get("GRASP_TYPE_BENCH_YCB"):
        from grasp_type_bench.objects import load_object

        out.append(("006_mustard_bottle (CoACD)", load_object("006_mustard_bottle")))
    return out


def _geometry(obj: Any) -> tuple[float, np.ndarray, np.ndarray]:
    """(rest height of the origin above the table [m], mesh lower and upper bounds in its frame)."""
    if isinstance(obj, PrimitiveObject):
        r, h = obj.size
        return obj.half_height, np.array([-r, -r, -h]), np.array([r, r, h])
    verts = np.asarray(obj.vertices)
    return -float(verts[:, 2].min()), verts.min(axis=0), verts.max(axis=0)


def _setup(obj: Any, arm: bool) -> tuple[mujoco.MjModel, mujoco.MjData, GraspExecutor]:
    """Scene with the object standing upright at (0.6, 0), robot parked, settled 0.4 s."""
    model = build_model(obj, arm=arm)
    data = mujoco.MjData(model)
    executor = GraspExecutor(model, arm=arm)
    rest, _lo, _hi = _geometry(obj)
    data.joint(C.OBJECT_JOINT).qpos = [0.6, 0.0, C.TABLE_TOP_Z + rest + 1e-3, 1, 0, 0, 0]
    executor.driver.park(data)
    executor.set_hand(data, executor.hand_targets(np.zeros(8)), teleport=True)
    mujoco.mj_step(model, data, nstep=round(C.SETTLE_TIME / model.opt.timestep))
    return model, data, executor


def _grasp(obj: Any, model: mujoco.MjModel, data: mujoco.MjData, ex: GraspExecutor) -> str:
    """Scripted power side grasp + lift; returns the failure reason (``none`` on success)."""
    _rest, lo, hi = _geometry(obj)
    origin = data.body(C.OBJECT_BODY).xpos.copy()
    centre = origin + (lo + hi) / 2.0
    centre[2] = min(centre[2], C.TABLE_TOP_Z + 0.08)
    pose, preshape = side_grasp_pose(centre, radius=float(hi[0] - lo[0]) / 2.0, gap=0.01)
    if not isinstance(obj, PrimitiveObject):
        preshape[6] = 0.9  # thumb rotation of the env tests' scripted grasp on YCB objects
    return ex.execute(data, GraspType.POWER, pose, preshape).failure_reason


def _collision_geoms(model: mujoco.MjModel) -> int:
    """Number of collidable geoms of the object body (convex hulls of a decomposed mesh)."""
    body = model.body(C.OBJECT_BODY).id
    mask = (model.geom_bodyid == body) & ((model.geom_contype | model.geom_conaffinity) != 0)
    return int(np.sum(mask))


def _time_steps(
    model: mujoco.MjModel, data: mujoco.MjData, steps: int, arm: bool, sway: bool, repeats: int
) -> tuple[float, float]:
    """Best-of-``repeats`` cost per mj_step [us] over ``steps`` steps; mean contact count."""
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, kind))
    mujoco.mj_getState(model, data, state, kind)
    act = np.array([model.actuator(a).id for a in C.ARM_ACTUATORS]) if arm else None
    home = np.asarray(C.ARM_HOME_QPOS)
    best, ncon = float("inf"), 0.0
    for _ in range(repeats):
        mujoco.mj_setState(model, data, state, kind)
        if sway and act is not None:
            data.qpos[[model.joint(j).qposadr[0] for j in C.ARM_JOINTS]] = home
            data.ctrl[act] = home
        contacts = 0
        elapsed = 0.0
        for k in range(steps // CHUNK):
            if sway and act is not None:
                t = k * CHUNK * model.opt.timestep
                data.ctrl[act] = home + 0.3 * np.sin(2 * np.pi * 0.5 * t + np.arange(7))
            t0 = time.perf_counter()
            mujoco.mj_step(model, data, nstep=CHUNK)
            elapsed += time.perf_counter() - t0
            contacts += data.ncon
        best = min(best, elapsed / steps)
        ncon = contacts / (steps // CHUNK)
    return 1e6 * best, ncon


def bench_physics(repeats: int, steps: int) -> list[dict[str, Any]]:
    rows = []
    for label, obj in _objects():
        for arm in (True, False):
            model, data, ex = _setup(obj, arm)
            free_us, free_con = _time_steps(model, data, steps, arm, sway=arm, repeats=repeats)
            reason = _grasp(obj, model, data, ex)
            lifted = data.body(C.OBJECT_BODY).xpos[2] > C.TABLE_TOP_Z + 0.1
            grasp_us, grasp_con = _time_steps(model, data, steps, arm, sway=False, repeats=repeats)
            rows.append(
                {
                    "object": label,
                    "robot": "arm" if arm else "floating",
                    "object_geoms": _collision_geoms(model),
                    "nv": model.nv,
                    "free_us": free_us,
                    "free_ncon": free_con,
                    "grasp_us": grasp_us,
                    "grasp_ncon": grasp_con,
                    "grasp_outcome": reason,
                    "held_in_air": bool(lifted),
                }
            )
    return rows


def bench_render(repeats: int, frames: int) -> list[dict[str, Any]]:
    rows = []
    cam = CameraConfig()
    first = True
    for label, obj in _objects():
        model, data, ex = _setup(obj, arm=True)
        mujoco.mj_forward(model, data)
        t0 = time.perf_counter()
        camera = DepthCamera(model, cam)
        camera.render(data)
        context_s = time.perf_counter() - t0
        try:
            steady = {}
            for view in ("parked", "hand at object"):
                if view == "hand at object":
                    _grasp(obj, model, data, ex)
                    mujoco.mj_forward(model, data)
                best = float("inf")
                for _ in range(repeats):
                    times = []
                    for _ in range(frames):
                        t1 = time.perf_counter()
                        camera.render(data)
                        times.append(time.perf_counter() - t1)
                    best = min(best, statistics.median(times))
                steady[view] = 1000 * best
        finally:
            camera.close()
        rows.append(
            {
                "object": label,
                "context": "first in process" if first else "later",
                "context_plus_first_frame_s": context_s,
                "steady_parked_ms": steady["parked"],
                "steady_hand_ms": steady["hand at object"],
            }
        )
        first = False
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    parser.add_argument("--steps", type=int, default=2000, help="physics steps per timing")
    parser.add_argument("--frames", type=int, default=50, help="frames per render timing")
    parser.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = parser.parse_args()
    render = bench_render(args.repeats, args.frames)  # first: the process's first GL context
    physics = bench_physics(args.repeats, args.steps)
    load = os.getloadavg()
    print(
        f"MuJoCo {mujoco.__version__}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}, "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load average "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, best of {args.repeats}\n"
    )
    print(
        "| object | robot | object collision geoms | free motion [us/step] (contacts) "
        "| grasping [us/step] (contacts) | steps/s grasping | grasp |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: | --- |")
    for r in physics:
        held = "held" if r["held_in_air"] else f"not held ({r['grasp_outcome']})"
        print(
            f"| {r['object']} | {r['robot']} | {r['object_geoms']} | {r['free_us']:.1f} "
            f"({r['free_ncon']:.1f}) | {r['grasp_us']:.1f} ({r['grasp_ncon']:.1f}) | "
            f"{1e6 / r['grasp_us']:.0f} | {held} |"
        )
    print(
        "\n| object | GL context | context + first frame [s] | depth frame, robot parked [ms] "
        "| depth frame, hand at object [ms] |"
    )
    print("| --- | --- | ---: | ---: | ---: |")
    for r in render:
        print(
            f"| {r['object']} | {r['context']} | {r['context_plus_first_frame_s']:.3f} | "
            f"{r['steady_parked_ms']:.2f} | {r['steady_hand_ms']:.2f} |"
        )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(
                {
                    "mujoco": mujoco.__version__,
                    "mujoco_gl": os.environ.get("MUJOCO_GL"),
                    "load_average": load,
                    "physics": physics,
                    "render": render,
                },
                fh,
                indent=1,
            )


if __name__ == "__main__":
    main()
