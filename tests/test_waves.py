"""Wave direction from a synthetic travelling density pattern."""

from __future__ import annotations

import numpy as np
import pytest

from granflow.analysis.waves import wave_speed


@pytest.mark.parametrize("speed", [4.0, -6.0, 30.0])
def test_a_travelling_pattern_gives_its_speed_and_direction(speed: float) -> None:
    rng = np.random.default_rng(0)
    dt = 0.02
    t = np.arange(4000) * dt
    heights = np.arange(10) * 1.56
    fine = np.convolve(rng.standard_normal(40 * (len(t) + 400)), np.ones(200) / 200, "same")
    # row h sees the pattern delayed by h / speed, sampled every dt (to a fortieth of dt)
    start = 200 * 40
    delays = np.round(heights / speed / dt * 40).astype(int)
    axis = np.stack([fine[start - d : start - d + 40 * len(t) : 40] for d in delays], axis=1)
    got, lag = wave_speed(t, heights, axis)
    assert np.sign(lag) == np.sign(speed)
    assert got == pytest.approx(speed, rel=0.05)  # parabolic peak refinement: 5 %


def _travelling(speed: float, amplitude: float, rng: np.random.Generator) -> np.ndarray:
    """A random pattern moving at ``speed`` along 24 boxes of 1.56, sampled every 0.02 s,
    smooth enough (a 0.8 s boxcar: power below about 1.5 Hz) for boxes 1.56 apart to
    resolve it at 4 d0/s and up."""
    dt, heights = 0.02, np.arange(24) * 1.56
    t = np.arange(2000) * dt
    fine = np.convolve(rng.standard_normal(40 * (len(t) + 1600)), np.ones(1600) / 1600, "same")
    fine /= fine.std()
    start = 800 * 40
    delays = np.round(heights / speed / dt * 40).astype(int)
    return amplitude * np.stack(
        [fine[start - d : start - d + 40 * len(t) : 40] for d in delays], axis=1
    )


@pytest.mark.parametrize("speed", [5.0, -8.0])
def test_the_kw_split_puts_a_travelling_pattern_on_its_side(speed: float) -> None:
    from granflow.analysis.waves import wave_split

    rng = np.random.default_rng(1)
    axis = _travelling(speed, 1.0, rng) + 0.05 * rng.standard_normal((2000, 24))
    split = wave_split(np.arange(2000) * 0.02, np.arange(24) * 1.56, axis, f_max=1.25)
    assert split.up_fraction == pytest.approx(1.0 if speed > 0 else 0.0, abs=0.05)
    typical = split.up_speed if speed > 0 else split.down_speed
    assert typical == pytest.approx(speed, rel=0.25)  # a ratio of mean |f| to mean |k|


def test_the_kw_split_measures_the_share_of_each_direction() -> None:
    """Power adds: an upward pattern of amplitude 1 over a downward one of amplitude
    sqrt(3) holds a quarter of the power."""
    from granflow.analysis.waves import wave_split

    rng = np.random.default_rng(2)
    axis = _travelling(4.0, 1.0, rng) + _travelling(-6.0, np.sqrt(3.0), rng)
    split = wave_split(np.arange(2000) * 0.02, np.arange(24) * 1.56, axis, f_max=1.25)
    assert split.up_fraction == pytest.approx(0.25, abs=0.06)
    assert split.up_speed > 0 > split.down_speed
