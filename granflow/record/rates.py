"""Statistics derived from consecutive samples, shared by every recorder."""

from __future__ import annotations

import math

from .model import Statistics

OUTFLOW_RATE = "outflow_rate"


class OutflowRate:
    """Adds ``outflow_rate`` to each statistics sample: particles discharged per simulated
    second since the previous sample (NaN at the first sample and when no time passed)."""

    def __init__(self) -> None:
        self._previous: tuple[float, float] | None = None

    def __call__(self, stats: Statistics) -> Statistics:
        """``stats`` with its ``outflow_rate``; remembers the sample for the next call."""
        t, discharged = stats.t, stats.values["discharged"]
        rate = math.nan
        if self._previous is not None and t > self._previous[0]:
            rate = (discharged - self._previous[1]) / (t - self._previous[0])
        self._previous = (t, discharged)
        return Statistics(stats.step, t, stats.values | {OUTFLOW_RATE: rate})
