"""The steady part of a run, by one rule for every measure that needs one: the discharge
rate, the density probe's mean, variance and spectrum, and the waves.

The rule, on the outflow N(t) (``steady_window``):

1. The flow searched runs from the first discharge to the last one (a jam that never clears
   ends the flow there) or, in a hopper that is not refilled, to the moment it runs low:
   when ``1 - LOW_FRACTION`` of its fill has left, if that comes first.
2. The outflow is counted in blocks of ``BLOCK_S``; the start-up transient (the first fall
   and packing, a burst well above the steady rate) ends at the truncation point of the
   marginal standard error rule (MSER, White 1997): the number of leading blocks d, at
   most half of them, that minimises var(rest) / (n - d), the squared standard error of
   the mean of the blocks that remain.
3. What remains is steady if it spans ``MIN_STEADY_S`` or more, holds ``MIN_EVENTS``
   discharges or more, and its two halves' rates do not differ both by more than
   ``MAX_DRIFT`` of their mean and by more than ``MAX_SIGMAS`` standard errors (from the
   scatter of its blocks): a drift the noise explains, or too small to matter, is steady.
   Otherwise the run never reached a steady state, and says why.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .discharge import cumulative_outflow

BLOCK_S = 0.25  # s: the outflow is counted in blocks this long
LOW_FRACTION = 0.3  # a hopper that is not refilled runs low when this share of its fill is left
MIN_STEADY_S = 2.0  # s: a steady window spans at least this long
MIN_EVENTS = 10  # ... and holds at least this many discharges
MAX_DRIFT = 0.1  # the window's two halves' rates differ by at most this share of their mean
MAX_SIGMAS = 3.0  # ... or by at most this many standard errors of their difference


@dataclass(frozen=True)
class Steady:
    """A run's steady window [t_start, t_end] (s), or why there is none (``reason``).

    ``searched`` is the span the rule looked in (None without two discharges); ``drift`` the
    difference of the window's halves' rates over their mean, ``drift_sigmas`` the same
    difference in standard errors.
    """

    t_start: float | None
    t_end: float | None
    reason: str | None
    searched: tuple[float, float] | None = None
    drift: float | None = None
    drift_sigmas: float | None = None

    @property
    def steady(self) -> bool:
        """Whether the run reached a steady state."""
        return self.reason is None

    @property
    def window(self) -> list[float] | None:
        """[t_start, t_end], or None without a steady state."""
        return None if self.t_start is None or self.t_end is None else [self.t_start, self.t_end]

    def to_dict(self) -> dict[str, Any]:
        """As ``analysis.json`` holds it, under ``steady``."""
        return {
            "status": "steady" if self.steady else "no steady state",
            "reason": self.reason,
            "window_s": self.window,
            "searched_s": None if self.searched is None else list(self.searched),
            "drift": self.drift,
            "drift_sigmas": self.drift_sigmas,
            "rule": {
                "block_s": BLOCK_S,
                "low_fraction": LOW_FRACTION,
                "min_steady_s": MIN_STEADY_S,
                "min_events": MIN_EVENTS,
                "max_drift": MAX_DRIFT,
                "max_sigmas": MAX_SIGMAS,
            },
        }


def mser_truncation(blocks: np.ndarray) -> int:
    """The number of leading values of ``blocks`` to drop, at most half of them, that
    minimises the variance of the rest over their number (MSER); ties keep the fewest.

    >>> int(mser_truncation(np.array([9.0, 8.0, 5.0, 5.1, 4.9, 5.0, 5.1, 4.9])))
    2
    """
    y = np.asarray(blocks, float)[::-1]
    count = np.arange(1, y.size + 1)
    mean = np.cumsum(y) / count
    square = np.cumsum(y**2) / count
    tail_var = (square - mean**2)[::-1]  # of blocks d.. for each d
    remaining = count[::-1]
    half = y.size // 2 + 1
    return int(np.argmin(tail_var[:half] / remaining[:half]))


def steady_window(
    event_times: np.ndarray,
    counts: np.ndarray | None = None,
    *,
    fill: int | None = None,
    block: float = BLOCK_S,
) -> Steady:
    """The steady window of an outflow by the module's rule; ``fill`` is the particles of a
    hopper that is not refilled (it runs low), None for a refilled one.

    A constant outflow after a burst at twice its rate is steady after the burst:

    >>> t = np.concatenate([np.arange(0, 3, 0.01), 3 + np.arange(0, 10, 0.02)])
    >>> s = steady_window(t)
    >>> s.steady, 2.9 <= s.t_start <= 3.3
    (True, True)
    """
    times, total = cumulative_outflow(event_times, counts)
    if times.size < 2:
        return Steady(None, None, f"{int(total[-1]) if total.size else 0} discharges: no flow")
    start, end = float(times[0]), float(times[-1])
    if fill is not None:
        low = np.searchsorted(total, (1.0 - LOW_FRACTION) * fill)
        if low < times.size:
            end = min(end, float(times[low]))
    searched = (start, end)
    n = int((end - start) // block)
    if n * block < MIN_STEADY_S:
        return Steady(
            None, None, f"the flow lasted {end - start:.3g} s, under {MIN_STEADY_S:g} s", searched
        )
    edges = start + block * np.arange(n + 1)
    steps = np.concatenate(([0.0], total))
    per_block = np.diff(steps[np.searchsorted(times, edges, side="right")])
    d = mser_truncation(per_block)
    t0 = float(edges[d])

    def outflow(a: float, b: float) -> float:
        at = steps[np.searchsorted(times, [a, b], side="right")]
        return float(at[1] - at[0])

    if end - t0 < MIN_STEADY_S or outflow(t0, end) < MIN_EVENTS:
        reason = (
            f"after the start-up transient (to {t0:.3g} s) {end - t0:.3g} s and "
            f"{outflow(t0, end):.0f} discharges remain (need {MIN_STEADY_S:g} s and {MIN_EVENTS})"
        )
        return Steady(None, None, reason, searched)
    mid = 0.5 * (t0 + end)
    first, second = outflow(t0, mid), outflow(mid, end)
    drift = abs(second - first) / (0.5 * (first + second))
    noise = np.sqrt(np.var(per_block[d:], ddof=1) * (end - t0) / block)
    sigmas = abs(second - first) / noise if noise > 0 else float(second != first) * np.inf
    if drift > MAX_DRIFT and sigmas > MAX_SIGMAS:
        reason = (
            f"the rate still changes: the halves of [{t0:.3g}, {end:.3g}] s differ by "
            f"{100 * drift:.0f} % ({sigmas:.1f} standard errors)"
        )
        return Steady(None, None, reason, searched, drift, float(sigmas))
    return Steady(t0, end, None, searched, drift, float(sigmas))
