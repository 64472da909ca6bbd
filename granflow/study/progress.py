"""A terminal progress line over a study's runs: done, failed, total and the ETA."""

from __future__ import annotations

import sys
import time
from typing import IO


class SweepProgress:
    """Redraws ``done / total, failed, ETA`` on ``stream`` after each run; silent when off."""

    def __init__(self, total: int, enabled: bool = True, stream: IO[str] | None = None) -> None:
        self.total, self.enabled = total, enabled
        self.stream = stream or sys.stderr
        self.done = self.failed = 0
        self.t0 = time.perf_counter()
        self._draw()

    def update(self, failed: bool = False) -> None:
        """Count one finished run."""
        self.done += 1
        self.failed += int(failed)
        self._draw()

    def _draw(self) -> None:
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.t0
        eta = (self.total - self.done) * elapsed / self.done if self.done else float("nan")
        self.stream.write(
            f"\rsweep: {self.done}/{self.total} runs done, {self.failed} failed, "
            f"ETA {eta:5.0f} s, {elapsed:5.0f} s elapsed "
        )
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
