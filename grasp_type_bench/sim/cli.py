"""``grasp-type-bench demo``: build the scene, run one scripted grasp, print its outcome."""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``demo`` subcommand."""
    parser = subparsers.add_parser(
        "demo",
        help="build the scene and run one scripted power grasp on a cylinder",
        description="Builds the Allegro + LBR4 scene with a 0.5 kg cylinder (7 cm x 20 cm), runs a "
        "scripted power grasp (approach, close, lift 15 cm, hold) and prints the outcome.",
    )
    parser.add_argument(
        "--floating", action="store_true", help="use the floating hand instead of the arm"
    )
    parser.add_argument("--json", action="store_true", help="print the outcome as JSON")
    parser.set_defaults(func=_demo)


def _demo(args: argparse.Namespace) -> int:
    from grasp_type_bench.grasp_types import GraspType
    from grasp_type_bench.sim import constants as C
    from grasp_type_bench.sim.scripted import (
        calibration_cylinder,
        settled_primitive_scene,
        side_grasp_pose,
    )

    arm = not args.floating
    obj = calibration_cylinder()
    t0 = time.perf_counter()
    _model, data, executor = settled_primitive_scene(obj, arm=arm)
    build_s = time.perf_counter() - t0
    pose, preshape = side_grasp_pose(data.body(C.OBJECT_BODY).xpos.copy(), radius=0.035, gap=0.01)
    t1 = time.perf_counter()
    outcome = executor.execute(data, GraspType.POWER, pose, preshape)
    trial_s = time.perf_counter() - t1
    info = outcome.to_info()
    if args.json:
        print(json.dumps({**info, "build_s": build_s, "trial_wall_s": trial_s}, indent=2))
        return 0 if outcome.success else 1
    print(
        f"scene: {'LBR4 + Allegro' if arm else 'floating Allegro'}, object {obj.object_id} "
        f"(built in {build_s:.2f} s)"
    )
    print(
        f"planned {info['planned_type']}, executed {info['executed_type']}, "
        f"lift_success={info['lift_success']}, in_hand={info['in_hand']}, "
        f"failure_reason={info['failure_reason']}"
    )
    print(
        f"object rise {info['object_rise'] * 100:.1f} cm, slip in palm "
        f"{info['object_displacement_in_palm'] * 1000:.2f} mm, {info['steps']} steps "
        f"({info['sim_time']:.2f} s simulated, {trial_s:.2f} s wall)"
    )
    print(
        "contact force per hand link [N]: "
        + ", ".join(f"{k.split('/')[-1]} {v:.1f}" for k, v in sorted(info["contacts"].items()))
    )
    return 0 if outcome.success else 1
