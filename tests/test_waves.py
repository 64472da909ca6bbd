"""The correlation lag of a synthetic travelling density pattern."""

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
