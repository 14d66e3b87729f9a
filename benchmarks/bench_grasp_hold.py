"""The physics-protocol experiment: do a scripted power grasp and a fingertip pinch hold a
cylinder in the air?

For each variant of :class:`~grasp_type_bench.sim.physics.PhysicsProtocol` (the default ``v1``,
one-field changes of it, and the earlier default ``v0``) a 0.5 kg cylinder (radius 35 mm,
half-height 10 cm) stands on the table;
the hand on the LBR4 arm runs a scripted power side grasp through the trial executor (approach,
close, stiffen, lift 15 cm, hold), then holds it in the air for a further 2 s. Measured over
those 2 s: creep (object motion relative to the palm frame [mm]), the deepest hand-object
penetration (every physics step [mm]) and the physics step cost [us]. A 1 kg variant shows the
hand holds 1 kg. Pinch rows grasp the same cylinder with a fingertip pinch from above (the
precision controller, :mod:`grasp_type_bench.sim.pinch`). The criterion for the chosen
protocol: creep < 1 mm and penetration < 1 mm, for the power grasp and the pinch.

    OMP_NUM_THREADS=1 MUJOCO_GL=egl .venv/bin/python benchmarks/bench_grasp_hold.py \\
        [--repeats 3] [--json out.json]

Prints a Markdown table; results go into docs/physics.md.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: before numpy is imported

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from typing import Any  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from grasp_type_bench.grasp_types import GraspType  # noqa: E402
from grasp_type_bench.sim import constants as C  # noqa: E402
from grasp_type_bench.sim.physics import (  # noqa: E402
    DEFAULT_PHYSICS,
    PHYSICS_PROTOCOLS,
    PhysicsProtocol,
)
from grasp_type_bench.sim.scripted import (  # noqa: E402
    calibration_cylinder,
    pinch_grasp_pose,
    settled_primitive_scene,
    side_grasp_pose,
)

HOLD_TIME = 2.0  # [s]
CREEP_LIMIT = 1e-3  # [m]
PENETRATION_LIMIT = 1e-3  # [m]


def variants() -> list[tuple[str, PhysicsProtocol, float]]:
    """(label, protocol, object mass [kg]) of every experiment row."""
    d = DEFAULT_PHYSICS
    v0 = PHYSICS_PROTOCOLS["v0"]

    def v(suffix: str, **changes: Any) -> PhysicsProtocol:
        return dataclasses.replace(d, name=f"{d.name}-{suffix}", **changes)

    return [
        (f"{d.name} (default)", d, 0.5),
        ("cone pyramidal", v("pyramidal", cone="pyramidal"), 0.5),
        ("impratio 1", v("impratio1", impratio=1.0), 0.5),
        ("noslip_iterations 5", v("noslip5", noslip_iterations=5), 0.5),
        ("object condim 3", v("condim3", object_condim=3), 0.5),
        ("object condim 6", v("condim6", object_condim=6), 0.5),
        ("object solref (0.02, 1)", v("solref-default", object_solref=(0.02, 1.0)), 0.5),
        (f"{d.name}, 1 kg cylinder", d, 1.0),
        ("v0 (2 ms step, the earlier default)", v0, 0.5),
        ("v0, 1 kg cylinder", v0, 1.0),
    ]


def _hand_object_penetration(
    model: mujoco.MjModel, data: mujoco.MjData, obj: int, hand: frozenset[int]
) -> float:
    worst = 0.0
    body_of = model.geom_bodyid
    for i in range(data.ncon):
        con = data.contact[i]
        b1, b2 = int(body_of[con.geom1]), int(body_of[con.geom2])
        if (b1 == obj and b2 in hand) or (b2 == obj and b1 in hand):
            worst = max(worst, -float(con.dist))
    return worst


#: The scripted pinch: from above, the pinch point 3 cm below the cylinder's top.
PINCH = np.array([0.0, 0.4, 0.0, 0.4, 0.0, 0.4, 1.396, 0.6])


def run_trial(
    physics: PhysicsProtocol, mass: float, arm: bool = True, grasp: str = "power"
) -> dict[str, Any]:
    """One grasp-lift-hold trial; returns the measurements of one table row."""
    obj = calibration_cylinder(mass)  # radius 35 mm, half-height 10 cm
    # upright at (0.6, 0), robot parked, hand open, settled, under the protocol under test
    model, data, executor = settled_primitive_scene(obj, arm=arm, physics=physics)
    center = data.body(C.OBJECT_BODY).xpos.copy()
    if grasp == "pinch":
        pose, preshape = pinch_grasp_pose(center + np.array([0.0, 0.0, 0.07]), PINCH, top=True)
        gtype = GraspType.PRECISION
    else:
        pose, preshape = side_grasp_pose(center, radius=obj.size[0], gap=0.01)
        gtype = GraspType.POWER
    start = time.perf_counter()
    outcome = executor.execute(data, gtype, pose, preshape)
    trial_s = time.perf_counter() - start

    obj_id = model.body(C.OBJECT_BODY).id
    hand = frozenset(model.body(n).id for n in (*C.HAND_BODIES, C.HAND_ROOT_BODY))
    palm = data.site(C.PALM_SITE)

    def in_palm() -> np.ndarray:
        return np.asarray(palm.xmat.reshape(3, 3).T @ (data.body(obj_id).xpos - palm.xpos))

    rel0 = in_palm()
    worst = _hand_object_penetration(model, data, obj_id, hand)
    step_s = 0.0
    n = round(HOLD_TIME / model.opt.timestep)
    for _ in range(n):
        t0 = time.perf_counter()
        mujoco.mj_step(model, data)
        step_s += time.perf_counter() - t0
        worst = max(worst, _hand_object_penetration(model, data, obj_id, hand))
    creep = float(np.linalg.norm(in_palm() - rel0))
    held = bool(outcome.lift_success) and float(data.body(obj_id).xpos[2]) > C.TABLE_TOP_Z + 0.15
    return {
        "grasp": grasp,
        "protocol": physics.name,
        "protocol_hash": physics.hash()[:12],
        "mass_kg": mass,
        "arm": arm,
        "failure_reason": outcome.failure_reason,
        "lift_success": bool(outcome.lift_success),
        "executed_type": outcome.executed_type,
        "held_after_2s": held,
        "lift_slip_mm": 1000 * outcome.object_displacement_in_palm,
        "creep_mm": 1000 * creep,
        "penetration_mm": 1000 * worst,
        "step_us": 1e6 * step_s / n,
        "trial_steps": outcome.steps,
        "trial_wall_s": trial_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--repeats",
        type=int,
        default=3,
        help="runs per row; the step cost is the best of them (physics results are deterministic)",
    )
    parser.add_argument("--json", default=None, help="also write the rows to this JSON file")
    args = parser.parse_args()
    rows: list[dict[str, Any]] = []
    plan = [(label, p, m, True, "power") for label, p, m in variants()]
    d = DEFAULT_PHYSICS
    five = dataclasses.replace(
        d, name=f"{d.name}-5ms", timestep=0.005, object_solref=(0.01, 1.0), table_solref=(0.01, 1.0)
    )
    plan += [
        (f"{d.name}, floating hand", d, 0.5, False, "power"),
        (f"{d.name}, precision pinch", d, 0.5, True, "pinch"),
        (f"{d.name}, precision pinch, floating hand", d, 0.5, False, "pinch"),
        (f"{d.name} with a 5 ms step", five, 0.5, True, "power"),
        (f"{d.name} with a 5 ms step, precision pinch", five, 0.5, True, "pinch"),
    ]
    for label, physics, mass, arm, grasp in plan:
        runs = [run_trial(physics, mass, arm, grasp) for _ in range(max(1, args.repeats))]
        row = dict(runs[0])
        deterministic = all(
            (r["creep_mm"], r["penetration_mm"]) == (row["creep_mm"], row["penetration_mm"])
            for r in runs
        )
        row["label"] = label
        row["step_us"] = min(r["step_us"] for r in runs)
        row["trial_wall_s"] = min(r["trial_wall_s"] for r in runs)
        row["deterministic"] = deterministic
        row["meets_criterion"] = bool(
            row["held_after_2s"]
            and row["creep_mm"] < 1000 * CREEP_LIMIT
            and row["penetration_mm"] < 1000 * PENETRATION_LIMIT
        )
        rows.append(row)
    load = os.getloadavg()
    print(
        f"MuJoCo {mujoco.__version__}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, "
        f"best of {args.repeats} for step cost\n"
    )
    print(
        "| variant | mass [kg] | lift | executed | lift slip [mm] | creep 2 s [mm] "
        "| max penetration [mm] | step [us] | criterion |"
    )
    print("| --- | ---: | --- | --- | ---: | ---: | ---: | ---: | --- |")
    for r in rows:
        lift = "yes" if r["lift_success"] else f"no ({r['failure_reason']})"
        print(
            f"| {r['label']} | {r['mass_kg']:.1f} | {lift} | {r['executed_type']} | "
            f"{r['lift_slip_mm']:.2f} | {r['creep_mm']:.3f} | {r['penetration_mm']:.3f} | "
            f"{r['step_us']:.1f} | {'met' if r['meets_criterion'] else 'NOT met'} |"
        )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(
                {"mujoco": mujoco.__version__, "load_average": load, "rows": rows}, fh, indent=1
            )


if __name__ == "__main__":
    main()
