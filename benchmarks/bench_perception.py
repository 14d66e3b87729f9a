"""Time the perception pipeline per stage and end to end, at 512 x 424, on one core.

Scenes are real MuJoCo depth renders of the scene (table, parked arm, one object at its most
probable resting pose in the test spawn region): the built-in objects always, the YCB objects of
the ``paper`` set too when ``GRASP_TYPE_BENCH_YCB`` is set.

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_perception.py [--repeats 50] [--json out.json]

Prints a table of median / p90 milliseconds per stage; numbers go into docs/perception.md.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: before numpy is imported
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from functools import partial  # noqa: E402

import numpy as np  # noqa: E402

from grasp_type_bench.perception import (  # noqa: E402
    PerceptionConfig,
    VoxelPCA,
    backproject,
    crop_workspace,
    extract_features,
    fit_table_plane,
    object_frame,
    oriented_box,
    table_aligned_box,
    voxel_grid,
)


def render_scenes(seed: int) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Depth frames of the paper objects (built-ins always, YCB when the data root is set)."""
    import mujoco

    from grasp_type_bench.objects import (
        CoacdParams,
        get_entry,
        load_object,
        object_set,
        sample_object_pose,
    )
    from grasp_type_bench.paths import ENV_YCB
    from grasp_type_bench.sim import constants as C
    from grasp_type_bench.sim.camera import DepthCamera
    from grasp_type_bench.sim.camera_config import CameraConfig
    from grasp_type_bench.sim.scene import build_model

    have_ycb = bool(os.environ.get(ENV_YCB))
    ids = [o for o in object_set("paper") if have_ycb or get_entry(o).source == "builtin"]
    # Depth renders only the visual mesh: a one-hull decomposition skips CoACD's search.
    fast_hulls = CoacdParams(
        threshold=1.0,
        max_convex_hull=1,
        preprocess_resolution=20,
        resolution=100,
        mcts_nodes=1,
        mcts_iterations=1,
        mcts_max_depth=1,
    )
    rng = np.random.default_rng(seed)
    frames = {}
    for object_id in ids:
        asset = load_object(object_id, coacd_params=fast_hulls)
        model = build_model(asset, arm=True)
        data = mujoco.MjData(model)
        for joint, q in zip(C.ARM_JOINTS, C.ARM_PARK_QPOS, strict=True):
            data.qpos[model.joint(joint).qposadr[0]] = q
        pose = sample_object_pose(asset, rng, C.SPAWN_TEST, C.TABLE_TOP_Z, pose_index=0)
        adr = model.joint(C.OBJECT_JOINT).qposadr[0]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, pose[:3, :3].flatten())
        data.qpos[adr : adr + 7] = [*pose[:3, 3], *quat]
        mujoco.mj_forward(model, data)
        with DepthCamera(model, CameraConfig()) as camera:
            frame = camera.render(data)
        frames[object_id] = (frame.depth, frame.intrinsics, frame.camera_pose)
    return frames


def timed(fn: Callable[[], object], repeats: int) -> list[float]:
    fn()  # warm-up (ray caches, imports)
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out.append((time.perf_counter() - start) * 1e3)
    return out


def bench_frame(
    frame, pca: VoxelPCA, config: PerceptionConfig, repeats: int
) -> dict[str, list[float]]:
    depth, k, pose = frame
    sk = dataclasses.replace(config, ransac_backend="sklearn")
    cloud, _ = backproject(depth, k, pose)
    mask = crop_workspace(cloud, config.workspace_low, config.workspace_high)
    ws = cloud[mask]
    plane, _ = fit_table_plane(ws, config)
    obj = ws[ws @ plane[:3] + plane[3] > config.min_height]
    frame_ = object_frame(obj, pose[:3, 3] - obj.mean(axis=0))
    grid = voxel_grid(ws, frame_)
    return {
        "backproject": timed(lambda: backproject(depth, k, pose), repeats),
        "crop": timed(
            lambda: cloud[crop_workspace(cloud, config.workspace_low, config.workspace_high)],
            repeats,
        ),
        "plane_numpy": timed(lambda: fit_table_plane(ws, config), repeats),
        "plane_sklearn": timed(lambda: fit_table_plane(ws, sk), repeats),
        "above_plane": timed(lambda: ws[ws @ plane[:3] + plane[3] > config.min_height], repeats),
        "frame": timed(lambda: object_frame(obj, pose[:3, 3] - obj.mean(axis=0)), repeats),
        "box": timed(lambda: oriented_box(obj, frame_), repeats),
        "table_box": timed(
            lambda: table_aligned_box(obj, plane, pose[:3, 3] - obj.mean(0)), repeats
        ),
        "grid": timed(lambda: voxel_grid(ws, frame_), repeats),
        "pca15": timed(lambda: pca.transform(grid), repeats),
        "end_to_end_numpy": timed(lambda: extract_features(depth, k, pose, pca, config), repeats),
        "end_to_end_sklearn": timed(lambda: extract_features(depth, k, pose, pca, sk), repeats),
    }


def bench_plane_vs_clutter(config: PerceptionConfig, repeats: int) -> dict[str, dict[str, float]]:
    """Plane-fit time of both backends as the table's share of the workspace points falls.

    sklearn's RANSACRegressor stops once a consensus is likely (its cost grows as the inlier
    share falls); the numpy backend scores a fixed number of hypotheses at once.
    """
    from grasp_type_bench.sim.constants import TABLE_TOP_Z

    rng = np.random.default_rng(0)
    low, high = config.workspace_low, config.workspace_high
    sk = dataclasses.replace(config, ransac_backend="sklearn")
    out = {}
    for share in (0.9, 0.6, 0.4, 0.25):
        n, k = 30000, int(share * 30000)
        xy = rng.uniform(low[:2], high[:2], size=(n, 2))
        z = np.r_[
            np.full(k, TABLE_TOP_Z), rng.uniform(TABLE_TOP_Z + 0.02, TABLE_TOP_Z + 0.3, n - k)
        ]
        cloud = np.column_stack([xy, z])
        out[f"table share {share:.2f}"] = {
            "numpy_ms": float(np.median(timed(partial(fit_table_plane, cloud, config), repeats))),
            "sklearn_ms": float(np.median(timed(partial(fit_table_plane, cloud, sk), repeats))),
        }
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to (Linux)")
    parser.add_argument("--json", help="write raw timings here")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})
    frames = render_scenes(args.seed)
    config = PerceptionConfig()
    grids = np.stack([extract_features(*f).grid for f in frames.values()])
    pca = VoxelPCA.fit(np.concatenate([grids] * 3), n_components=min(15, 3 * len(grids)))
    results: dict[str, dict[str, list[float]]] = {}
    for object_id, frame in frames.items():
        results[object_id] = bench_frame(frame, pca, config, args.repeats)
        f = extract_features(*frame)
        print(f"{object_id}: {len(f.points)} object points, {int(f.grid.sum())} occupied voxels")
    stages = next(iter(results.values())).keys()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"\nall objects pooled, {args.repeats} runs each; load average {load[0]:.1f}")
    print(f"{'stage':20s} {'min ms':>8s} {'median ms':>10s} {'p90 ms':>8s}")
    summary = {}
    for stage in stages:
        pooled = np.concatenate([results[o][stage] for o in results])
        summary[stage] = {
            "min_ms": float(np.min(pooled)),
            "median_ms": float(np.median(pooled)),
            "p90_ms": float(np.percentile(pooled, 90)),
        }
        row = summary[stage]
        print(f"{stage:20s} {row['min_ms']:8.2f} {row['median_ms']:10.2f} {row['p90_ms']:8.2f}")
    clutter = bench_plane_vs_clutter(config, max(5, args.repeats // 5))
    print("\nplane fit vs the table's share of the workspace points (median ms)")
    for name, row in clutter.items():
        print(f"{name:20s} numpy {row['numpy_ms']:6.2f}   sklearn {row['sklearn_ms']:6.2f}")
    if args.json:
        meta = {
            "load_average": load,
            "python": platform.python_version(),
            "machine": platform.machine(),
            "numpy": np.__version__,
        }
        with open(args.json, "w") as fh:
            json.dump(
                {"meta": meta, "summary": summary, "clutter": clutter, "raw": results}, fh, indent=1
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
