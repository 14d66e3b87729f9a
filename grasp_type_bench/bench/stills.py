"""Stills for the report: one success and one failure per planner, re-run from their records.

A results directory holds outcomes, not pictures. For each planner this picks one successful
trial and one failed trial that got as far as closing the hand (else any failure), re-runs each
from its record's seeds (:func:`~grasp_type_bench.bench.replay.replay_trial`, the benchmark's
own trial function) and renders the frame that shows it best (the end of the lift). A re-run
whose outcome differs from its record (other planner keyword arguments, another package
version) says so in its caption.
"""

from __future__ import annotations

import base64
import html
import io
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from grasp_type_bench.bench.records import TrialRecord

__all__ = ["Still", "choose_trials", "render_stills", "stills_html"]

#: Failure reasons of trials that closed the hand on the object: the most telling failures.
_CLOSED_FAILURES = ("wrong_type", "lift_failed", "no_contact")
#: Outcome fields a re-run must reproduce.
_OUTCOME = ("failure_reason", "executed_type", "lift_success")


@dataclass(frozen=True)
class Still:
    """One rendered trial.

    Attributes:
        kind: ``"success"`` or ``"failure"``.
        record: The stored record it re-ran.
        frame: (H, W, 3) uint8 image.
        reproduced: Whether the re-run's outcome equals the record's.
        rerun_reason: The re-run's failure reason.
    """

    kind: str
    record: TrialRecord
    frame: np.ndarray
    reproduced: bool
    rerun_reason: str

    @property
    def caption(self) -> str:
        """One line: the trial and its outcome."""
        r = self.record
        text = (
            f"{r.planner} {r.requested_type}, {r.object_id} pose {r.pose_index}: "
            f"{'success' if r.success else r.failure_reason} (executed {r.executed_type})"
        )
        if not self.reproduced:
            text += f"; the re-run gave {self.rerun_reason}"
        return text


def choose_trials(records: Sequence[TrialRecord]) -> dict[str, dict[str, TrialRecord]]:
    """Per planner, its first success and its most telling failure, in trial-key order."""
    chosen: dict[str, dict[str, TrialRecord]] = {}
    for record in sorted(records, key=lambda r: r.key):
        picks = chosen.setdefault(record.planner, {})
        if record.success:
            picks.setdefault("success", record)
        elif record.failure_reason in _CLOSED_FAILURES:
            if picks.get("failure") is None or picks["failure"].failure_reason not in (
                _CLOSED_FAILURES
            ):
                picks["failure"] = record
        else:
            picks.setdefault("failure", record)
    return chosen


def render_stills(
    results_dir: str | os.PathLike[str],
    planner_kwargs: Mapping[str, Mapping[str, Any]] | None = None,
    view: Mapping[str, Any] | None = None,
) -> list[Still]:
    """Re-run and render the chosen trials of a results directory (planners that are not
    registered here, e.g. the synthetic trial function's, are left out).

    Args:
        results_dir: The benchmark's results directory.
        planner_kwargs: Keyword arguments per planner name to re-run with (default: those of
            the record's planner identity; schema-1 records, which lack it: none).
        view: :class:`~grasp_type_bench.envs.rendering.ViewCamera` fields (default 480 x 360).
    """
    from grasp_type_bench.bench.replay import replay_trial, still_frame
    from grasp_type_bench.bench.runner import make_task
    from grasp_type_bench.bench.store import read_results
    from grasp_type_bench.planners.registry import _REGISTRY

    results = read_results(results_dir)
    protocol = results.header.protocol
    registered = set(_REGISTRY.names())
    stills = []
    for planner, picks in sorted(choose_trials(results.records).items()):
        if planner not in registered:  # e.g. the synthetic trial function's planners
            continue
        for kind in ("success", "failure"):
            record = picks.get(kind)
            if record is None:
                continue
            kwargs = (planner_kwargs or {}).get(planner)
            if kwargs is None and record.planner_identity is not None:
                kwargs = dict(record.planner_identity["kwargs"])  # as the trial ran (schema 2)
            task = make_task(
                protocol,
                planner,
                record.requested_type,
                record.object_id,
                record.pose_index,
                record.trial_index,
                kwargs,
            )
            replay = replay_trial(task, fps=5.0, view=dict(view or {"width": 480, "height": 360}))
            same = all(replay.record[k] == getattr(record, k) for k in _OUTCOME)
            stills.append(
                Still(kind, record, still_frame(replay), same, replay.record["failure_reason"])
            )
    return stills


def stills_html(stills: Sequence[Still]) -> str:
    """An HTML section with the stills as inline PNG (the report stays self-contained)."""
    from PIL import Image

    parts = ['<h2 id="stills">Trials: one success and one failure per planner</h2>']
    if not stills:
        parts.append('<p class="note">No trials to show.</p>')
    for still in stills:
        buf = io.BytesIO()
        Image.fromarray(still.frame).save(buf, format="PNG", optimize=True)
        data = base64.b64encode(buf.getvalue()).decode("ascii")
        caption = html.escape(still.caption)
        parts.append(
            f'<figure><img alt="{caption}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(still.kind)}: {caption}</figcaption></figure>"
        )
    return "\n".join(parts) + "\n"
