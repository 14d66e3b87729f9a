"""Approach tracking: how far the palm overshoots and lags its planned grasp pose, per motion
profile, on the arm and the floating hand.

Each case runs a real trial (``GraspExecutor``) on a small cylinder parked at the table's far
corner, out of the way, with palm poses over the test region (top-down and side grasps at three
heights): the hand approaches through free space, closes on nothing and the trial ends
``no_contact``. The executor's observer records the palm site every control period. Reported per
(hand, profile): the largest overshoot past the planned pose along the approach axis during the
approach and its settle [mm], the final position error at the end of the settle [mm], and the
largest tracking error during the motion [mm].

Run: ``python benchmarks/bench_approach.py [--profiles linear min_jerk] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.executor import GraspExecutor, TrialConfig
from grasp_type_bench.sim.poses import pose_to_matrix
from grasp_type_bench.sim.primitives import PrimitiveObject
from grasp_type_bench.sim.scene import build_model
from grasp_type_bench.sim.scripted import SCRIPTED_PRESHAPE, palm_quat

#: (approach axis, thumb axis) of the probed palm orientations.
ORIENTATIONS = {
    "top": ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0)),
    "side_robot": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "side_camera": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
}


def poses() -> list[np.ndarray]:
    """Palm poses over the test region (3 x 3 positions x 3 orientations)."""
    out = []
    for x, y, (name, (axis, thumb)) in itertools.product(
        (0.5, 0.65, 0.8), (-0.15, 0.0, 0.15), ORIENTATIONS.items()
    ):
        z = C.TABLE_TOP_Z + (0.2 if name == "top" else 0.12)
        out.append(np.concatenate([[x, y, z], palm_quat(np.array(axis), np.array(thumb))]))
    return out


def run_case(arm: bool, profile: str) -> dict[str, float]:
    """Largest overshoot, final error and tracking error over all poses [mm]."""
    obj = PrimitiveObject(kind="cylinder", size=(0.02, 0.03), mass=0.1)
    model = build_model(obj, arm=arm)
    data = mujoco.MjData(model)
    config = dataclasses.replace(TrialConfig(), motion_profile=profile)
    executor = GraspExecutor(model, arm=arm, config=config)
    site = model.site(C.PALM_SITE).id
    over, final, track, reached = [], [], [], 0
    for pose in poses():
        mujoco.mj_resetData(model, data)
        data.joint(C.OBJECT_JOINT).qpos = [0.92, 0.42, C.TABLE_TOP_Z + 0.031, 1, 0, 0, 0]
        executor.driver.park(data)
        mujoco.mj_forward(model, data)
        axis = pose_to_matrix(pose)[:3, 0]
        samples: list[tuple[str, np.ndarray]] = []
        executor.observer = lambda d, phase, s=samples: s.append((phase, d.site_xpos[site].copy()))
        outcome = executor.execute(data, GraspType.POWER, pose, SCRIPTED_PRESHAPE)
        moving = [p for ph, p in samples if ph == "approach"]
        if outcome.failure_reason != "no_contact" or not moving:
            continue
        reached += 1
        err = np.array(moving) - pose[:3]
        over.append(max(0.0, float((err @ axis).max())))
        final.append(float(np.linalg.norm(err[-1])))
        start = pose[:3] - config.backoff * axis
        # tracking: distance from the straight approach line
        along = (np.array(moving) - start) @ axis
        line = start + np.outer(np.clip(along, 0, config.backoff), axis)
        track.append(float(np.linalg.norm(np.array(moving) - line, axis=1).max()))
    return {
        "poses": reached,
        "overshoot_max_mm": 1000 * max(over),
        "overshoot_median_mm": 1000 * float(np.median(over)),
        "final_error_max_mm": 1000 * max(final),
        "off_line_max_mm": 1000 * max(track),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profiles", nargs="+", default=["linear", "min_jerk"])
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    rows = []
    print(f"load average: {os.getloadavg()[0]:.2f}")
    print(
        "| hand | profile | poses | overshoot max / median [mm] | final error max [mm] | "
        "off the line max [mm] |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for arm, profile in itertools.product((True, False), args.profiles):
        row = {"hand": "arm" if arm else "floating", "profile": profile, **run_case(arm, profile)}
        rows.append(row)
        print(
            f"| {row['hand']} | {profile} | {row['poses']} | {row['overshoot_max_mm']:.2f} / "
            f"{row['overshoot_median_mm']:.2f} | {row['final_error_max_mm']:.2f} | "
            f"{row['off_line_max_mm']:.2f} |"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
