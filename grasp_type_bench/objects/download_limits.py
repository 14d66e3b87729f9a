"""The bounds of every download: deadline, timeouts, sizes, member counts, retries."""

from __future__ import annotations

import time
from dataclasses import dataclass

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.objects.http_get import Budget

__all__ = ["DownloadLimits"]


@dataclass(frozen=True)
class DownloadLimits:
    """Bounds of every download (defaults fit the YCB archives with a wide margin).

    Attributes:
        timeout: Socket timeout of each connect and read [s].
        deadline: Total time one archive may take, retries included [s].
        max_archive_bytes: Largest archive accepted [bytes] (google_16k archives: ~10 MB).
        max_unpacked_bytes: Most bytes one archive may unpack to [bytes].
        max_members: Most files and folders in one archive.
        max_checksum_bytes: Largest ``SHA256SUMS`` file read [bytes].
        retries: Range requests after a dropped connection, per archive.
    """

    timeout: float = 60.0
    deadline: float = 1800.0
    max_archive_bytes: int = 1 << 29
    max_unpacked_bytes: int = 1 << 30
    max_members: int = 1000
    max_checksum_bytes: int = 1 << 20
    retries: int = 3

    def __post_init__(self) -> None:
        for name in ("timeout", "deadline"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ConfigError(f"{name} must be a positive number of seconds, got {value!r}")
        for name in (
            "max_archive_bytes",
            "max_unpacked_bytes",
            "max_members",
            "max_checksum_bytes",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"{name} must be a positive integer, got {value!r}")
        if isinstance(self.retries, bool) or not isinstance(self.retries, int) or self.retries < 0:
            raise ConfigError(f"retries must be an integer >= 0, got {self.retries!r}")

    def budget(self, max_bytes: int, retries: int = 0) -> Budget:
        """The budget of one transfer starting now."""
        return Budget(self.timeout, time.monotonic() + self.deadline, max_bytes, retries)
