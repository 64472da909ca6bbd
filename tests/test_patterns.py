"""The measures behind the paper's statements on how the patterns change: the contrast of
the axis density (``holes.pattern_contrast``) and the curvature of the log-log spectrum
(``spectrum.loglog_curvature``), each against fields and spectra whose answer is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granflow.analysis.holes import pattern_contrast
from granflow.analysis.spectrum import Spectrum, loglog_curvature, power_spectrum

WINDOW_S = 0.02  # the density observer's 100 steps of 2e-4 s


def _times(seconds: float = 40.0) -> np.ndarray:
    return np.arange(0.0, seconds, WINDOW_S)


def test_a_uniform_density_has_no_contrast() -> None:
    t = _times()
    assert pattern_contrast(t, np.full((len(t), 8), 2.3)) == 0.0


def test_the_contrast_of_a_modulated_density_is_its_smoothed_rms() -> None:
    """rho = 2 (1 + A cos(2 pi t / T)): the moving median over 2 s, four whole periods, is 2,
    the 0.1 s Gaussian smoothing keeps exp(-(2 pi 0.1 / T)^2 / 2) of A, and the root mean
    square of a cosine is its amplitude over sqrt 2 (within 3 %)."""
    t, amplitude, period = _times(), 0.2, 0.5
    axis = np.repeat((2.0 * (1.0 + amplitude * np.cos(2 * np.pi * t / period)))[:, None], 6, 1)
    kept = math.exp(-((2 * math.pi * 0.1 / period) ** 2) / 2)
    expected = amplitude * kept / math.sqrt(2)
    assert pattern_contrast(t, axis) == pytest.approx(expected, rel=0.03)


def test_the_contrast_counts_only_boxes_that_hold_bulk() -> None:
    """Empty heights (the fill's surface has passed) neither dilute nor add contrast."""
    t = _times()
    rng = np.random.default_rng(3)
    bulk = 2.0 * (1.0 + 0.1 * rng.standard_normal((len(t), 4)))
    with_empty = np.hstack([bulk, np.zeros((len(t), 4))])
    assert pattern_contrast(t, with_empty) == pytest.approx(pattern_contrast(t, bulk), rel=1e-12)
    assert pattern_contrast(t, np.zeros((len(t), 4))) is None


def _spectrum(freq: np.ndarray, power: np.ndarray) -> Spectrum:
    return Spectrum(freq, power, 0.02, 4, 2 * len(freq), "hann", 1.0)


def test_a_power_law_spectrum_is_straight() -> None:
    f = np.arange(1, 1500) / 60.0
    curved = loglog_curvature(_spectrum(f, 3.0 * f**-2.7))
    assert curved is not None
    assert abs(curved.c) < 1e-10


def test_the_curvature_of_a_parabola_in_log_log() -> None:
    """log10 P = 1 - 2 x + 0.4 x^2 gives c = 0.4; with the noise of four averaged segments
    the fit still finds it within three of its errors. (Averaging a parabola over a band
    shifts it by c times the spread of x there: 1e-3 of c.)"""
    f = np.arange(1, 1500) / 60.0
    x = np.log10(f)
    exact = loglog_curvature(_spectrum(f, 10 ** (1 - 2 * x + 0.4 * x**2)))
    assert exact is not None and exact.c == pytest.approx(0.4, rel=1e-3)
    rng = np.random.default_rng(5)
    noisy = 10 ** (1 - 2 * x + 0.4 * x**2) * rng.chisquare(8, len(f)) / 8
    fit = loglog_curvature(_spectrum(f, noisy))
    assert fit is not None and abs(fit.c - 0.4) < 3 * fit.stderr


def test_curvature_needs_the_whole_band() -> None:
    """A spectrum that starts above the band's low edge (a short series) has no curvature
    there: the variants are compared on one band."""
    f = np.arange(1, 300) / 4.0  # from 0.25 Hz
    assert loglog_curvature(_spectrum(f, f**-2.0)) is None


def test_white_noise_is_flat_and_straight() -> None:
    rng = np.random.default_rng(11)
    spec = power_spectrum(rng.standard_normal(3000), WINDOW_S, n_segments=4)
    fit = loglog_curvature(spec)
    assert fit is not None and abs(fit.c) < 3 * fit.stderr + 0.02
