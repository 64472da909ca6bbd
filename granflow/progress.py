"""A terminal progress line: steps, ETA, particles left and particle-steps per second."""

from __future__ import annotations

import shutil
import sys
import time
from typing import IO, Any

from .interfaces import Observer
from .simulation import Simulation
from .triggers import Periodic


class Progress(Observer):
    """Redraws one status line on ``stream`` at most every ``interval`` seconds."""

    def __init__(
        self, total_steps: int, stream: IO[str] | None = None, interval: float = 0.5
    ) -> None:
        self.total = total_steps
        self.stream = stream or sys.stderr
        self.interval = interval
        self.trigger = Periodic(max(total_steps // 1000, 50))

    def start(self, simulation: Simulation) -> None:
        self.t0 = self.last = time.perf_counter()
        self.step0 = simulation.step

    def observe(self, simulation: Simulation, force: bool = False) -> None:
        now = time.perf_counter()
        if now - self.last < self.interval and not force:
            return
        self.last = now
        done = simulation.step - self.step0
        elapsed = max(now - self.t0, 1e-9)
        eta = (self.total - done) * elapsed / max(done, 1)
        width = 30
        filled = int(width * done / max(self.total, 1))
        bar = "#" * filled + "-" * (width - filled)
        rate = simulation.summary_rate()
        line = (
            f"[{bar}] {done}/{self.total} steps  ETA {eta:6.0f} s  "
            f"{simulation.state.n_alive} particles  {rate:.3g} particle-steps/s"
        )
        self.stream.write(f"\r{fit_to_terminal(line, stream=self.stream)}")
        self.stream.flush()

    def end(self, simulation: Simulation, summary: dict[str, Any]) -> None:
        self.observe(simulation, force=True)
        self.stream.write("\n")
        self.stream.flush()


def fit_to_terminal(line: str, columns: int | None = None, stream: IO[str] | None = None) -> str:
    """``line`` cut to the width of the terminal (of ``stream``, when it is one), so that
    a redrawn line never wraps; a stream that is no terminal gets the whole line."""
    if columns is None:
        if stream is not None and not stream.isatty():
            return line
        columns = shutil.get_terminal_size().columns
    width = columns - 1
    return line if len(line) <= width else line[: max(width - 1, 0)] + "…"


class PlacementProgress:
    """A line 'placing particles: k of n' while a scene places many particles."""

    def __init__(self, stream: IO[str] | None = None) -> None:
        self.stream = stream or sys.stderr

    def __call__(self, placed: int, total: int) -> None:
        done = placed >= total
        line = fit_to_terminal(f"placing particles: {placed} of {total}", stream=self.stream)
        self.stream.write(f"\r{line}" + ("\n" if done else ""))
        self.stream.flush()
