"""Which way density fluctuations travel in the lab: the lag of their correlation between
neighbouring heights (``granflow.analysis.holes`` tracks the holes themselves)."""

from __future__ import annotations

import numpy as np


def neighbour_lag(t: np.ndarray, axis: np.ndarray, max_lag: float = 1.0) -> float:
    """Lag (s) of density fluctuations from one box to the box above, > 0 when they arrive
    above later (travel up): the peak, within ``max_lag``, of the cross-correlation of
    neighbouring rows averaged over all neighbouring pairs, refined by a parabola through
    the peak and its two neighbours. ``axis`` is (windows, heights), lowest row first."""
    step = float(np.median(np.diff(t)))
    x = axis - axis.mean(axis=0)
    x = x / np.maximum(x.std(axis=0), 1e-12)
    n = len(x)
    max_k = max(1, min(int(round(max_lag / step)), n // 4))
    lags = np.arange(-max_k, max_k + 1)
    below, above = x[:, :-1], x[:, 1:]
    corr = np.array(  # a loop over lags (dozens), each a whole-array product
        [
            np.mean(below[max(0, -k) : n - max(0, k)] * above[max(0, k) : n + min(0, k)])
            for k in range(-max_k, max_k + 1)
        ]
    )
    peak = int(np.argmax(corr))
    shift = 0.0
    if 0 < peak < len(lags) - 1:
        a, b, c = corr[peak - 1 : peak + 2]
        denominator = a - 2 * b + c
        shift = 0.5 * (a - c) / denominator if denominator != 0 else 0.0
    return float((lags[peak] + shift) * step)


def wave_speed(
    t: np.ndarray, heights: np.ndarray, axis: np.ndarray, max_lag: float = 1.0
) -> tuple[float, float]:
    """(speed in d0/s, > 0 upwards; lag per box in s) of density fluctuations along the
    axis, from ``neighbour_lag``; the speed is infinite when the lag is zero."""
    lag = neighbour_lag(t, axis, max_lag)
    spacing = float(np.mean(np.diff(heights)))
    return (spacing / lag if lag != 0 else float("inf")), lag
