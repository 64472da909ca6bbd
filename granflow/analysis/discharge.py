"""Outflow of a hopper: cumulative discharge, the steady rate and how the flow ended (the
2D Beverloo law is ``beverloo``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


def cumulative_outflow(
    event_times: np.ndarray, counts: np.ndarray | None = None, t: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative number discharged N(t), as (times, N): at the sorted events, or on ``t``.

    ``counts`` gives the particles per event (one event may discharge several); default 1.
    Events need not come sorted; on a grid ``t``, N counts the events at or before each time:

    >>> times, n = cumulative_outflow([0.3, 0.1, 0.2], counts=[1, 2, 1])
    >>> times.tolist(), n.tolist()
    ([0.1, 0.2, 0.3], [2.0, 3.0, 4.0])
    >>> cumulative_outflow([0.3, 0.1, 0.2], t=[0.0, 0.2, 1.0])[1].tolist()
    [0.0, 2.0, 3.0]
    """
    times = np.asarray(event_times, float).ravel()
    order = np.argsort(times, kind="stable")
    times = times[order]
    n = np.ones(times.size) if counts is None else np.asarray(counts, float).ravel()[order]
    total = np.cumsum(n)
    if t is None:
        return times, total
    t = np.asarray(t, float)
    idx = np.searchsorted(times, t, side="right")
    return t, np.concatenate(([0.0], total))[idx]


@dataclass(frozen=True)
class RateFit:
    """A steady discharge rate (particles/s) fitted on [t_start, t_end].

    ``fano`` is the variance of counts per unit time over the rate: 1 for a Poisson outflow,
    below 1 for a regular one, above 1 for a bursty one.
    """

    rate: float
    stderr: float
    intercept: float
    t_start: float
    t_end: float
    n_discharged: float
    fano: float

    def __str__(self) -> str:
        return (
            f"{self.rate:.4g} +/- {self.stderr:.2g} particles/s over "
            f"[{self.t_start:.4g}, {self.t_end:.4g}] s"
        )


def discharge_rate(
    event_times: np.ndarray,
    t_start: float | None = None,
    t_end: float | None = None,
    counts: np.ndarray | None = None,
    n_blocks: int = 20,
    n_grid: int = 1000,
) -> RateFit:
    """Slope of a least-squares line through N(t) on [t_start, t_end] (default: first to last
    event), with a standard error from the scatter of counts in ``n_blocks`` sub-windows.

    Residuals of N(t) are a random walk, not independent, so the fit's own error would be far
    too small; for increments of variance D per unit time the slope's variance is 6 D / (5 T).
    A particle every 10 ms is a rate of 100 per second, and far more regular than Poisson:

    >>> fit = discharge_rate(np.arange(1, 1001) * 0.01)
    >>> round(fit.rate), fit.fano < 0.01
    (100, True)
    """
    times, total = cumulative_outflow(event_times, counts)
    if times.size < 2:
        raise ValueError("need at least two discharge events")
    a = times[0] if t_start is None else float(t_start)
    b = times[-1] if t_end is None else float(t_end)
    if not b > a:
        raise ValueError(f"empty window [{a}, {b}]")
    span = b - a
    steps = np.concatenate(([0.0], total))
    grid = np.linspace(a, b, n_grid)
    slope, intercept = np.polyfit(grid - a, steps[np.searchsorted(times, grid, side="right")], 1)
    edges = np.linspace(a, b, n_blocks + 1)
    n_edges = steps[np.searchsorted(times, edges, side="right")]
    per_block = np.diff(n_edges)
    diffusion = np.var(per_block, ddof=1) / (span / n_blocks)
    stderr = np.sqrt(1.2 * diffusion / span)
    return RateFit(
        rate=float(slope),
        stderr=float(stderr),
        intercept=float(intercept),
        t_start=float(a),
        t_end=float(b),
        n_discharged=float(n_edges[-1] - n_edges[0]),
        fano=float(diffusion / slope) if slope > 0 else float("nan"),
    )


FLOW_QUIET = 0.5  # s: a hopper that has let no particle out for this long is not flowing


@dataclass(frozen=True)
class FlowState:
    """How a run's outflow ended: the last discharge, whether particles still left at the
    end, and when a jam that never cleared began (None if none)."""

    last_discharge_s: float | None
    flowing_at_end: bool
    jammed_at_s: float | None


def flow_state(events: list[dict[str, Any]], t_end: float, remaining: int) -> FlowState:
    """The run's flow state from its events: flowing at ``t_end`` when particles remain and
    one left within ``FLOW_QUIET``; jammed from the ``since`` of the last ``clog_started``
    that no ``clog_ended`` follows (the ``clogs`` controller's events).

    >>> events = [{"type": "discharged", "t": 1.0}, {"type": "clog_started", "t": 1.5,
    ...           "since": 1.0}]
    >>> flow_state(events, 9.0, 200)
    FlowState(last_discharge_s=1.0, flowing_at_end=False, jammed_at_s=1.0)
    """
    last = None
    jammed = None
    for event in events:
        if event["type"] == "discharged":
            last = float(event["t"])
        elif event["type"] == "clog_started":
            jammed = float(event.get("since", event["t"]))
        elif event["type"] == "clog_ended":
            jammed = None
    flowing = remaining > 0 and last is not None and t_end - last <= FLOW_QUIET
    return FlowState(last, flowing, jammed)
