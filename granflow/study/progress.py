"""Progress over a study's runs (done, failed, total and the ETA): one line redrawn on a
terminal, or a line per finished run in a log."""

from __future__ import annotations

import sys
import time
from typing import IO


class SweepProgress:
    """Redraws ``done / total, failed, ETA`` on ``stream`` after each run, or with
    ``lines`` writes it as a new line per run (for a log), the line starting with ``what``
    (the command's word); silent when off."""

    def __init__(
        self,
        total: int,
        enabled: bool = True,
        stream: IO[str] | None = None,
        lines: bool = False,
        what: str = "sweep",
    ) -> None:
        self.total, self.enabled, self.lines, self.what = total, enabled, lines, what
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
        if not self.enabled or (self.lines and not self.done):
            return
        elapsed = time.perf_counter() - self.t0
        eta = (self.total - self.done) * elapsed / self.done if self.done else float("nan")
        text = (
            f"{self.what}: {self.done}/{self.total} runs done, {self.failed} failed, "
            f"ETA {eta:5.0f} s, {elapsed:5.0f} s elapsed"
        )
        self.stream.write(f"{text}\n" if self.lines else f"\r{text} ")
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        if self.enabled and not self.lines:
            self.stream.write("\n")
            self.stream.flush()
