"""``grasp-type-bench show``: run one benchmark trial and write its video, a still, or watch it."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["phase_ranges", "register"]


def register(subparsers: Any) -> None:
    """Add the ``show`` subcommand."""
    p = subparsers.add_parser(
        "show",
        help="run one benchmark trial and write its video (MP4/GIF) and/or a still (PNG)",
        description="Run one trial of a benchmark protocol's cell (planner, object, pose, grasp "
        "type) with the protocol's seeds, as `grasp-type-bench bench` runs it, and record it "
        "from the free view camera (arm, hand and object in view). Prints the outcome.",
    )
    p.add_argument("--planner", required=True, help="registered planner name")
    p.add_argument("--object", required=True, dest="object_id", help="object id of the protocol")
    p.add_argument("--pose", type=int, default=0, help="pose index in the protocol [0]")
    p.add_argument("--type", required=True, choices=("precision", "power"), dest="grasp_type")
    p.add_argument(
        "--protocol",
        default="auto",
        help="protocol name; 'auto' (default) as for `bench`: 'paper' when the YCB data root "
        "holds the paper objects, else 'paper-builtin'",
    )
    p.add_argument("--trial", type=int, default=0, help="repeat index within the cell [0]")
    p.add_argument("--planner-kwargs", default=None, help="JSON object of planner keyword args")
    p.add_argument("--out", default=None, help="video file to write (.mp4 or .gif)")
    p.add_argument("--still", default=None, help="still image to write (.png)")
    p.add_argument(
        "--viewer",
        action="store_true",
        help="afterwards, play the trial in a mujoco.viewer window until it is closed (needs a "
        "display)",
    )
    p.add_argument(
        "--fps",
        type=float,
        default=25.0,
        help="frames per simulated second, at most one per 20 ms control period [25]",
    )
    p.add_argument("--width", type=int, default=640, help="frame width [px] (even for MP4) [640]")
    p.add_argument("--height", type=int, default=480, help="frame height [px] [480]")
    p.set_defaults(func=_show)


def phase_ranges(phases: list[str]) -> str:
    """``"pre_grasp 0, approach 1-25, ..."``: the frame index range of each phase, in order."""
    parts: list[str] = []
    start = 0
    for i in range(1, len(phases) + 1):
        if i == len(phases) or phases[i] != phases[start]:
            span = f"{start}" if i - 1 == start else f"{start}-{i - 1}"
            parts.append(f"{phases[start]} {span}")
            start = i
    return ", ".join(parts)


def _show(args: argparse.Namespace) -> int:
    from grasp_type_bench import preflight
    from grasp_type_bench.bench.media import check_output_path
    from grasp_type_bench.errors import ConfigError

    if args.out is None and args.still is None and not args.viewer:
        raise ConfigError("nothing to do: give --out FILE.mp4|.gif, --still FILE.png or --viewer")
    if args.out is not None:
        check_output_path(args.out, "video")
        if args.out.lower().endswith(".mp4") and (args.width % 2 or args.height % 2):
            raise ConfigError(f"MP4 needs an even --width and --height, got {args.width}x"
                              f"{args.height}")  # fmt: skip
    if args.still is not None:
        check_output_path(args.still, "still")
    if not 0 < args.fps < float("inf"):
        raise ConfigError(f"--fps must be > 0 [frames per simulated second], got {args.fps!r}")
    kwargs = preflight.parse_json_object(args.planner_kwargs, "--planner-kwargs") or {}
    protocol, why = preflight.resolve_protocol(args.protocol)
    preflight.select_protocol_objects(protocol, [args.object_id])
    preflight.check_planners([args.planner], {args.planner: kwargs})
    preflight.check_objects_available([args.object_id])

    from grasp_type_bench.bench.replay import cell_task, replay_trial, still_frame, watch

    task = cell_task(
        protocol, args.planner, args.object_id, args.pose, args.grasp_type, args.trial, kwargs
    )
    view = {"width": args.width, "height": args.height}
    print(f"protocol {protocol.name!r}: {why}", file=sys.stderr)
    replay = replay_trial(task, fps=args.fps, view=view)
    rec = replay.record
    print(
        f"{rec['planner']} {rec['requested_type']} on {rec['object_id']} pose {rec['pose_index']} "
        f"(protocol {protocol.name!r}, pose seed {rec['pose_seed']}, planner seed "
        f"{rec['planner_seed']}): success={rec['success']}, lift_success={rec['lift_success']}, "
        f"planned {rec['planned_type']}, executed {rec['executed_type']}, failure_reason "
        f"{rec['failure_reason']}"
    )
    height, width = replay.frames[0].shape[:2]
    print(
        f"{len(replay.frames)} frames {width}x{height} at {replay.fps:g} fps "
        f"({phase_ranges(replay.phases)})"
    )
    if args.out is not None:
        from grasp_type_bench.bench.media import write_video

        print(f"wrote {write_video(args.out, replay.frames, replay.fps)}")
    if args.still is not None:
        from grasp_type_bench.bench.media import write_png

        print(f"wrote {write_png(args.still, still_frame(replay))}")
    if args.viewer:
        watch(replay)
    return 0
