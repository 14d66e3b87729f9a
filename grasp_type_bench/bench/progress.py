"""Progress bars of a benchmark run, with an ETA that leaves the warm-up out.

The first trial of each worker also pays for the imports, the model loads and the first scene
compile (seconds, where a trial takes a fraction of one), so an ETA from the mean since the start
overshoots badly on the first ticks (2:24:36 for a 3-minute run). :class:`Eta` measures the rate
from the moment the first ``warmup`` trials (one per worker) are done, and says "estimating"
until it has two trials past that point.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

__all__ = ["Eta", "RunProgress", "format_duration"]


def format_duration(seconds: float) -> str:
    """``H:MM:SS`` (or ``M:SS`` under an hour)."""
    total = max(0, round(seconds))
    hours, rest = divmod(total, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class Eta:
    """Remaining-time estimate of ``total`` units done at a steady rate after a warm-up.

    Args:
        total: Units (trials) to do.
        warmup: Units whose time is left out of the rate (one per worker).
        clock: Seconds since an arbitrary origin (default :func:`time.perf_counter`).
    """

    def __init__(
        self, total: int, warmup: int = 1, clock: Callable[[], float] = time.perf_counter
    ) -> None:
        self.total = int(total)
        self.warmup = max(0, int(warmup))
        self._clock = clock
        self.done = 0
        self._mark: tuple[float, int] | None = None  # (time, done) when the warm-up ended
        self._last = clock()

    def update(self, n: int = 1) -> None:
        """``n`` more units done now."""
        self.done += n
        self._last = self._clock()
        if self._mark is None and self.done >= min(self.warmup, self.total):
            self._mark = (self._last, self.done)

    def rate(self) -> float | None:
        """Units per second since the warm-up ended, or None before two units past it."""
        if self._mark is None:
            return None
        t0, n0 = self._mark
        if self.done - n0 < 2 or self._last <= t0:
            return None
        return (self.done - n0) / (self._last - t0)

    def remaining_s(self) -> float | None:
        """Seconds left at :meth:`rate`, or None while estimating."""
        rate = self.rate()
        if rate is None:
            return None
        return (self.total - self.done) / rate

    def text(self) -> str:
        """``"3.2 trial/s, ETA 1:23"``, or ``"ETA estimating (warm-up)"``."""
        rate, left = self.rate(), self.remaining_s()
        if rate is None or left is None:
            return "ETA estimating (warm-up: imports, models, first scenes)"
        return f"{rate:.2f} trial/s, ETA {format_duration(left)}"


class RunProgress:
    """A tqdm bar on stderr with :class:`Eta` as its postfix (a no-op when disabled)."""

    def __init__(self, total: int, desc: str, unit: str, warmup: int, enabled: bool) -> None:
        from tqdm import tqdm

        self.eta = Eta(total, warmup)
        self._unit = unit
        self._bar: Any = tqdm(
            total=total,
            desc=desc,
            unit=unit,
            disable=not enabled,
            dynamic_ncols=True,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]",
        )

    def update(self, n: int = 1) -> None:
        """Advance by ``n`` and refresh the ETA."""
        self.eta.update(n)
        self._bar.set_postfix_str(self.eta.text().replace("trial/s", f"{self._unit}/s"), False)
        self._bar.update(n)

    def close(self) -> None:
        """Close the bar."""
        self._bar.close()

    def __enter__(self) -> RunProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
