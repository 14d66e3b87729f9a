"""Arm reachability study: share of typical palm poses the LBR4 IK reaches, per palm orientation,
for robot pedestal heights and object-region distances (a layout study behind docs/robot.md).

Poses: objects at x = region centre + {-0.2, 0, 0.2} m, y in {-0.2, 0, 0.2} m, heights
{5, 12, 24} cm (27 per orientation); top grasps 6 cm above the top, side grasps 9 cm out from the
object axis (palm at least 8 cm above the table). Run:
``python benchmarks/bench_reach.py [--pedestals 0.4 0.6 0.8] [--regions 0.55 0.65]``.
"""

from __future__ import annotations

import argparse
import itertools
import json

import numpy as np

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.driver import _RESTART_SEEDS
from grasp_type_bench.sim.ik import ArmIK
from grasp_type_bench.sim.scene import compose_scene
from grasp_type_bench.sim.scripted import palm_quat

#: name -> (palm approach axis, thumb axis) in the world; "top_f*": fingers along *, "side_*":
#: the face whose outward normal is * (p = +, m = -), thumb up.
ORIENTATIONS = {
    "top_fingers+x": ((0, 0, -1), (0, 1, 0)),
    "top_fingers+y": ((0, 0, -1), (-1, 0, 0)),
    "top_fingers-y": ((0, 0, -1), (1, 0, 0)),
    "top_fingers-x": ((0, 0, -1), (0, -1, 0)),
    "side_+x(camera)": ((-1, 0, 0), (0, 0, 1)),
    "side_-x(robot)": ((1, 0, 0), (0, 0, 1)),
    "side_+y": ((0, -1, 0), (0, 0, 1)),
    "side_-y": ((0, 1, 0), (0, 0, 1)),
}


def study(pedestal: float, table_x: float) -> dict[str, int]:
    """Reachable poses (of 27) per orientation for one layout."""
    spec = compose_scene()
    spec.body("pedestal").pos = [0.0, 0.0, pedestal / 2]
    spec.geom("pedestal").size = [0.12, pedestal / 2, 0.0]
    spec.site("robot_mount").pos = [0.0, 0.0, pedestal / 2]
    ik = ArmIK(spec.compile())
    seeds = [C.ARM_HOME_QPOS, *_RESTART_SEEDS]
    out = {}
    for name, (axis, thumb) in ORIENTATIONS.items():
        ax = np.array(axis, dtype=float)
        quat = palm_quat(ax, np.array(thumb, dtype=float))
        ok = 0
        for dx, y, h in itertools.product((-0.2, 0.0, 0.2), (-0.2, 0.0, 0.2), (0.05, 0.12, 0.24)):
            centre = np.array([table_x + dx, y, C.TABLE_TOP_Z + h / 2])
            if name.startswith("top"):
                pos = centre + np.array([0.0, 0.0, h / 2 + 0.06])
            else:
                pos = centre - ax * 0.09
                pos[2] = max(pos[2], C.TABLE_TOP_Z + 0.08)
            ok += ik.solve(pos, quat, seeds=seeds).success
        out[name] = ok
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--pedestals", type=float, nargs="+", default=[0.4, 0.6, 0.8])
    parser.add_argument("--regions", type=float, nargs="+", default=[0.55, 0.65])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = []
    for pedestal, table_x in itertools.product(args.pedestals, args.regions):
        res = study(pedestal, table_x)
        rows.append(
            {"pedestal_m": pedestal, "table_x_m": table_x, **res, "total": sum(res.values())}
        )
        if not args.json:
            cells = " ".join(f"{k}={v}" for k, v in res.items())
            print(
                f"pedestal {pedestal:.2f} m, object region centre x {table_x:.2f} m: {cells} "
                f"(total {sum(res.values())}/{27 * len(res)})",
                flush=True,
            )
    if args.json:
        print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
