"""``grasp-type-bench show`` (a video of one benchmark trial, as a user runs it), the re-run of a
trial from its protocol's seeds, the report's stills and the video writer."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from grasp_type_bench.bench.media import check_output_path, write_png, write_video
from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.bench.records import TrialRecord
from grasp_type_bench.bench.replay import cell_task, replay_trial, still_frame
from grasp_type_bench.errors import ConfigError

HAS_FFMPEG = all(importlib.util.find_spec(m) for m in ("imageio", "imageio_ffmpeg"))
#: A paper-builtin cell whose trial reaches the lift (the heuristic lifts the juice box here).
CELL = ("heuristic", "builtin/orange_juice_box", 0, "precision")


def _read_video(path: Path) -> list[np.ndarray]:
    if path.suffix == ".gif":
        with Image.open(path) as im:
            frames = []
            for k in range(im.n_frames):
                im.seek(k)
                frames.append(np.asarray(im.convert("RGB")))
            return frames
    import imageio.v2 as imageio

    return list(imageio.mimread(path, memtest=False))


def _diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())


def test_show_writes_a_video_of_the_trial(tmp_path: Path) -> None:
    planner, object_id, pose, gtype = CELL
    video = tmp_path / ("trial.mp4" if HAS_FFMPEG else "trial.gif")
    still = tmp_path / "still.png"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "grasp_type_bench.cli", "show", "--protocol", "paper-builtin",
         "--planner", planner, "--object", object_id, "--pose", str(pose), "--type", gtype,
         "--out", str(video), "--still", str(still), "--fps", "10", "--width", "160",
         "--height", "120"],
        capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    match = re.search(r"(\d+) frames 160x120 at 10 fps \((.*)\)", proc.stdout)
    assert match, proc.stdout
    n_frames = int(match.group(1))
    ranges = {}
    for part in match.group(2).split(", "):
        phase, span = part.split(" ")
        lo, _, hi = span.partition("-")
        ranges[phase] = (int(lo), int(hi or lo))
    frames = _read_video(video)
    assert len(frames) == n_frames
    assert all(f.shape == (120, 160, 3) for f in frames)
    assert Image.open(still).size == (160, 120)
    # the trial reached the hand closing: the arm moved, the fingers closed
    assert {"pre_grasp", "approach", "close"} <= set(ranges), ranges
    mid = {p: frames[(lo + hi) // 2] for p, (lo, hi) in ranges.items()}
    assert _diff(frames[0], mid["approach"]) > 0.3  # the arm moves in
    assert _diff(mid["approach"], frames[ranges["close"][1]]) > 0.1  # the fingers close
    if "lift_success=True" in proc.stdout:  # the object rose with the hand
        assert _diff(mid["close"], frames[ranges["lift"][1]]) > 0.3


def test_replay_reproduces_the_benchmark_record() -> None:
    from grasp_type_bench.bench.trial import run_trial

    task = cell_task(get_protocol("smoke"), "heuristic", "builtin/mustard_bottle", 0, "power")
    expected = TrialRecord.from_dict(run_trial(task)).comparable_dict()
    replay = replay_trial(task, fps=5.0, view={"width": 64, "height": 48})
    assert TrialRecord.from_dict(replay.record).comparable_dict() == expected
    assert replay.frames and all(f.shape == (48, 64, 3) for f in replay.frames)
    assert len(replay.frames) == len(replay.phases) == len(replay.qpos)
    assert still_frame(replay).shape == (48, 64, 3)


def test_cell_task_refuses_what_is_not_in_the_protocol() -> None:
    smoke = get_protocol("smoke")
    with pytest.raises(ConfigError, match=r"object 'builtin/mustard' is not in protocol 'smoke'"):
        cell_task(smoke, "heuristic", "builtin/mustard", 0, "power")
    with pytest.raises(ConfigError, match=r"pose 1 out of range: protocol 'smoke' has poses 0..0"):
        cell_task(smoke, "heuristic", "builtin/mustard_bottle", 1, "power")


def test_report_stills_show_a_trial_per_planner(tmp_path: Path) -> None:
    from grasp_type_bench.bench.report import write_report
    from grasp_type_bench.bench.runner import run_benchmark
    from grasp_type_bench.bench.stills import choose_trials, render_stills

    out = tmp_path / "results"
    run_benchmark("smoke", ["heuristic"], out, backend="serial", objects=["builtin/chips_can"])
    stills = render_stills(out, view={"width": 64, "height": 48})
    from grasp_type_bench.bench.store import read_results

    picks = choose_trials(read_results(out).records)["heuristic"]
    assert [s.kind for s in stills] == [k for k in ("success", "failure") if k in picks]
    assert all(s.reproduced and s.frame.shape == (48, 64, 3) for s in stills)
    files = write_report(out, plots=False, stills=True)
    page = files.paths["report.html"].read_text(encoding="utf-8")
    assert page.count("<figure><img") == len(stills) and stills[0].caption in page


def test_video_and_png_writers(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (48, 64, 3), dtype=np.uint8) for _ in range(5)]
    suffixes = [".gif", ".mp4"] if HAS_FFMPEG else [".gif"]
    for suffix in suffixes:
        path = write_video(tmp_path / f"v{suffix}", frames, fps=10)
        back = _read_video(path)
        assert len(back) == 5 and back[0].shape == (48, 64, 3)
    assert Image.open(write_png(tmp_path / "s.png", frames[0])).size == (64, 48)
    with pytest.raises(ConfigError, match=r"video file 'v.avi' must end in .mp4 or .gif"):
        check_output_path("v.avi", "video")
    with pytest.raises(ConfigError, match="does not exist"):
        check_output_path(tmp_path / "no" / "v.gif", "video")
    if HAS_FFMPEG:
        with pytest.raises(ConfigError, match="MP4 frames need an even width and height"):
            write_video(tmp_path / "odd.mp4", [np.zeros((5, 5, 3), np.uint8)], fps=10)
