"""Which way density waves travel: the lag of density fluctuations between heights, and the
split of their k-omega power into parts travelling up and down."""

from __future__ import annotations

from dataclasses import dataclass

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


@dataclass(frozen=True)
class WaveSplit:
    """The fluctuation power of a space-time density split by the direction it travels.

    ``up_fraction``: the share of power at phase speeds against the flow (upwards);
    ``up_speed`` (> 0) and ``down_speed`` (< 0): the typical phase speed of each part, the
    power-weighted mean ``|f|`` over the power-weighted mean ``|k|`` (d0/s)."""

    up_fraction: float
    up_speed: float
    down_speed: float
    power_up: float
    power_down: float


def kw_spectrum(
    t: np.ndarray, heights: np.ndarray, axis: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(f in Hz, k in 1/length, power[f, k]) of ``axis`` (windows, heights), each row's mean
    removed and a Hann window applied in time and in height against leakage. In numpy's sign
    convention a wave travelling up (towards larger heights) has f and k of opposite signs."""
    x = np.asarray(axis, float)
    x = x - x.mean(axis=0)
    x = x * np.hanning(len(x))[:, None] * np.hanning(x.shape[1])[None, :]
    power = np.abs(np.fft.fft2(x)) ** 2
    f = np.fft.fftfreq(len(x), float(np.median(np.diff(t))))
    k = np.fft.fftfreq(x.shape[1], float(np.mean(np.diff(heights))))
    return f, k, power


def wave_split(
    t: np.ndarray, heights: np.ndarray, axis: np.ndarray, f_max: float | None = None
) -> WaveSplit:
    """Split the k-omega power of the axis density into waves travelling up and down: a
    Fourier mode (f, k) travels at phase speed -f / k, up when f k < 0. Modes with f = 0 or
    k = 0 (standing or uniform) belong to neither. Boxes a apart resolve wavelengths down to
    2 a only: a wave at speed v puts power above f = v / (2 a) at aliased k, so give
    ``f_max`` below that for the slowest speed that matters (all modes count without it)."""
    f, k, power = kw_spectrum(t, heights, axis)
    ff, kk = np.meshgrid(f, k, indexing="ij")
    moving = (ff != 0) & (kk != 0)
    if f_max is not None:
        moving &= np.abs(ff) <= f_max
    up = moving & (ff * kk < 0)
    down = moving & (ff * kk > 0)

    def typical_speed(part: np.ndarray) -> float:
        weight = power[part]
        if weight.sum() == 0:
            return float("nan")
        return float(np.sum(weight * np.abs(ff[part])) / np.sum(weight * np.abs(kk[part])))

    p_up, p_down = float(power[up].sum()), float(power[down].sum())
    total = p_up + p_down
    return WaveSplit(
        up_fraction=p_up / total if total > 0 else float("nan"),
        up_speed=typical_speed(up),
        down_speed=-typical_speed(down),
        power_up=p_up,
        power_down=p_down,
    )
