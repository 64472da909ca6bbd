"""Power spectra of density series, log-log slopes on a stated band, and a shot-noise null model.

The paper's density is itself a filter: a box of side b crossed at speed v and a mean over
n_avg frames of dt each are two boxcars, with first zeros at v / b and 1 / (n_avg dt). Above
them the spectrum falls steeply whatever the flow does, so ``propose_band`` keeps a fit below
both, and ``shot_noise_spectrum`` gives what independent particles would show through the same
measurement.

Spectra use non-overlapping segments (the paper averages four) with a Hann window by default: a
rectangular window leaks power as 1/f^2 from low frequencies and flattens any spectrum steeper
than that. The Hann window correlates neighbouring bins, which ``fit_slope`` accounts for in its
standard error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy import signal
from scipy.optimize import brentq
from scipy.special import polygamma

from .density import BOX, N_AVG, BoxGrid, DensitySeries, WindowMean
from .fits import error_scale

_PAIRS_PER_CHUNK = 1 << 21
PAPER_SLOPE = (-2.7, 0.2)  # Ristow & Herrmann's Fig. 3: the probe spectrum's slope and error


@dataclass(frozen=True)
class Spectrum:
    """One-sided power spectral density (series units^2 per Hz) averaged over segments."""

    freq: np.ndarray
    power: np.ndarray
    dt: float
    n_segments: int
    segment_length: int
    window: str
    bin_correlation: float
    """Variance inflation 1 + 2 sum_m rho_m of a slope fit from correlated neighbouring bins."""

    @property
    def df(self) -> float:
        """Frequency resolution, 1 / segment duration."""
        return 1.0 / (self.segment_length * self.dt)

    @property
    def nyquist(self) -> float:
        """Highest frequency of the series, 1 / (2 dt)."""
        return 0.5 / self.dt


@dataclass(frozen=True)
class SlopeFit:
    """Least-squares line log10 P = intercept + slope log10 f over the band [f_lo, f_hi]."""

    slope: float
    stderr: float
    intercept: float
    f_lo: float
    f_hi: float
    n_points: int

    @property
    def alpha(self) -> float:
        """The exponent of 1/f^alpha."""
        return -self.slope

    def __str__(self) -> str:
        return (
            f"slope {self.slope:.3f} +/- {self.stderr:.3f} over [{self.f_lo:.4g}, {self.f_hi:.4g}]"
            f" Hz ({self.n_points} bins)"
        )


@dataclass(frozen=True)
class Band:
    """A fitting band and the measurement cut-offs it was chosen against (all in Hz)."""

    f_lo: float
    f_hi: float
    f_avg: float
    f_cross: float

    @property
    def decades(self) -> float:
        """Width of the band in decades."""
        return float(np.log10(self.f_hi / self.f_lo))


Detrend = Literal["linear", "constant"] | None  # what scipy.signal.detrend may remove


def power_spectrum(
    series: np.ndarray,
    dt: float,
    n_segments: int = 4,
    window: str = "hann",
    detrend: Detrend = "constant",
) -> Spectrum:
    """PSD of a series sampled every ``dt``, averaged over ``n_segments`` disjoint segments.

    The trailing remainder of len(series) / n_segments is dropped; the zero frequency is omitted.
    """
    x = np.asarray(series, float).ravel()
    length = len(x) // n_segments
    if n_segments < 1 or length < 8:
        raise ValueError(f"{len(x)} samples is too short for {n_segments} segments")
    seg = x[: length * n_segments].reshape(n_segments, length)
    if detrend:
        seg = signal.detrend(seg, axis=1, type=detrend)
    w = signal.get_window(window, length)
    spec = np.fft.rfft(seg * w, axis=1)
    power = np.mean(np.abs(spec) ** 2, axis=0) * (dt / np.sum(w**2))
    power[1:] *= 2.0
    if length % 2 == 0:
        power[-1] /= 2.0
    w2 = np.fft.fft(w**2)
    rho = np.abs(w2[1 : length // 2]) ** 2 / np.abs(w2[0]) ** 2
    return Spectrum(
        freq=np.fft.rfftfreq(length, dt)[1:],
        power=power[1:],
        dt=float(dt),
        n_segments=n_segments,
        segment_length=length,
        window=window,
        bin_correlation=float(1.0 + 2.0 * rho.sum()),
    )


def log_power_sigma(n_averaged: int) -> float:
    """Standard deviation of log10 of a periodogram bin averaged over ``n_averaged``
    independent segments (a chi-squared variable with 2 n degrees of freedom):
    sqrt(trigamma(n)) / ln 10, the same for every bin."""
    return float(np.sqrt(polygamma(1, n_averaged)) / np.log(10.0))


def loglog_fit(
    freq: np.ndarray,
    power: np.ndarray,
    f_lo: float,
    f_hi: float,
    inflation: float = 1.0,
    sigma: np.ndarray | float | None = None,
) -> SlopeFit:
    """Least-squares slope of log10 power against log10 frequency on [f_lo, f_hi].

    With ``sigma`` (each bin's standard deviation of log10 power) the fit is weighted by
    1 / sigma^2 and the standard error is the one the bins' errors give, scaled by
    ``fits.error_scale`` (sqrt(chi2/dof) where chi2/dof > 1); without it, from the
    residuals. Either is multiplied by sqrt(inflation) for correlated bins.
    """
    f = np.asarray(freq, float)
    p = np.asarray(power, float)
    m = (f >= f_lo) & (f <= f_hi) & (f > 0) & (p > 0)
    n = int(m.sum())
    if n < 3:
        raise ValueError(f"only {n} frequency bins in [{f_lo:.4g}, {f_hi:.4g}] Hz; need 3")
    x, y = np.log10(f[m]), np.log10(p[m])
    w = np.ones(n) if sigma is None else 1.0 / np.broadcast_to(sigma, f.shape)[m] ** 2
    xm, ym = np.average(x, weights=w), np.average(y, weights=w)
    sxx = np.sum(w * (x - xm) ** 2)
    slope = np.sum(w * (x - xm) * (y - ym)) / sxx
    intercept = ym - slope * xm
    resid = y - intercept - slope * x
    chi2_per_dof = float(np.sum(w * resid**2) / (n - 2))
    variance = chi2_per_dof / sxx if sigma is None else error_scale(chi2_per_dof) ** 2 / sxx
    stderr = np.sqrt(variance * inflation)
    return SlopeFit(float(slope), float(stderr), float(intercept), float(f_lo), float(f_hi), n)


def fit_slope(spectrum: Spectrum, f_lo: float, f_hi: float) -> SlopeFit:
    """Log-log slope of a spectrum over [f_lo, f_hi], weighted by the bins' errors (from the
    number of segments averaged), its error allowing for the window's bin correlation."""
    sigma = log_power_sigma(spectrum.n_segments)
    return loglog_fit(spectrum.freq, spectrum.power, f_lo, f_hi, spectrum.bin_correlation, sigma)


CURVATURE_BAND = (0.2, 12.5)  # Hz: in every variant's spectrum, 60 s and 340 s alike
CURVATURE_PER_DECADE = 10


@dataclass(frozen=True)
class Curvature:
    """The quadratic term ``c`` of log10 P = a + b x + c x^2, x = log10 f, on [f_lo, f_hi]:
    c > 0 where the log-log spectrum curves upwards with frequency, 0 on a straight line."""

    c: float
    stderr: float
    f_lo: float
    f_hi: float
    n_points: int


def loglog_curvature(
    spectrum: Spectrum,
    f_lo: float = CURVATURE_BAND[0],
    f_hi: float = CURVATURE_BAND[1],
    per_decade: int = CURVATURE_PER_DECADE,
) -> Curvature | None:
    """The curvature of the log-log spectrum on [f_lo, f_hi]: a parabola through the mean
    log10 power in ``per_decade`` equal bands a decade (so that each decade weighs the same,
    not the many high bins), its error from the residuals; None where the spectrum does not
    cover the band or fewer than 5 bands hold bins."""
    f, p = spectrum.freq, spectrum.power
    if f[0] > f_lo or f[-1] < f_hi:
        return None
    edges = np.logspace(
        np.log10(f_lo), np.log10(f_hi), round(per_decade * np.log10(f_hi / f_lo)) + 1
    )
    which = np.digitize(f, edges) - 1
    inside = (which >= 0) & (which < len(edges) - 1) & (p > 0)
    counts = np.bincount(which[inside], minlength=len(edges) - 1)
    held = counts > 0
    if held.sum() < 5:
        return None
    x = np.bincount(which[inside], np.log10(f[inside]), len(counts))[held] / counts[held]
    y = np.bincount(which[inside], np.log10(p[inside]), len(counts))[held] / counts[held]
    coef, cov = np.polyfit(x, y, 2, cov=True)
    return Curvature(float(coef[0]), float(np.sqrt(cov[0, 0])), f_lo, f_hi, int(held.sum()))


MIN_DECADES = 1.0  # a slope is a slope only over a decade of frequency or more
MIN_BINS = 20  # ... and through 20 bins or more


def band_bins(spectrum: Spectrum, f_lo: float, f_hi: float) -> int:
    """Frequency bins of ``spectrum`` in [f_lo, f_hi]."""
    return int(np.count_nonzero((spectrum.freq >= f_lo) & (spectrum.freq <= f_hi)))


def measurable(spectrum: Spectrum, band: Band) -> str | None:
    """None when ``band`` is wide enough for a slope (``MIN_DECADES``, ``MIN_BINS``);
    otherwise why not, and the series duration that would make it so."""
    bins = band_bins(spectrum, band.f_lo, band.f_hi)
    if band.decades >= MIN_DECADES and bins >= MIN_BINS:
        return None
    # a decade down from f_hi with the lowest bin at f_lo = k df, and MIN_BINS bins in it
    k = band.f_lo / spectrum.df
    segment = max(k * 10**MIN_DECADES / band.f_hi, MIN_BINS / (band.f_hi * 0.9))
    return (
        f"not measurable at this duration: the band below the cut-offs, [{band.f_lo:.3g}, "
        f"{band.f_hi:.3g}] Hz, spans {band.decades:.2f} decades and {bins} bins (a slope needs "
        f"{MIN_DECADES:g} decade and {MIN_BINS} bins: about "
        f"{segment * spectrum.n_segments:.0f} s of steady series in {spectrum.n_segments} "
        "segments)"
    )


def band_edge_error(spectrum: Spectrum, band: Band, factor: float = 1.25) -> float:
    """How far the slope moves when the band's edges move by ``factor`` (the lower edge
    both ways, the upper only down, since above it lies the measurement's filter): the
    largest change among the fits that keep at least ``MIN_BINS`` bins."""
    base = fit_slope(spectrum, band.f_lo, band.f_hi).slope
    moved = []
    for lo, hi in (
        (band.f_lo * factor, band.f_hi),
        (max(band.f_lo / factor, spectrum.freq[0]), band.f_hi),
        (band.f_lo, band.f_hi / factor),
    ):
        if band_bins(spectrum, lo, hi) >= MIN_BINS:
            moved.append(abs(fit_slope(spectrum, lo, hi).slope - base))
    return float(max(moved, default=0.0))


def high_band(spectrum: Spectrum, band: Band) -> tuple[float, float] | None:
    """The band above the box-transit frequency and below the averaging cut-off and half the
    Nyquist frequency, where the measurement itself shapes the spectrum; None if empty."""
    lo, hi = band.f_cross, min(band.f_avg, 0.5 * spectrum.nyquist)
    return (lo, hi) if band_bins(spectrum, lo, hi) >= 3 else None


def cutoffs(n_avg: int, frame_dt: float, speed: float, box: float = BOX) -> tuple[float, float]:
    """(f_avg, f_cross): first zero of the n_avg-frame mean, and the box-crossing rate v / b."""
    return 1.0 / (n_avg * frame_dt), abs(speed) / box


def _boxcar_tilt(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """d ln sinc^2(x) / d ln x = 2 (pi x cot(pi x) - 1), for 0 <= x < 1."""
    px = np.pi * x
    with np.errstate(divide="ignore", invalid="ignore"):
        exact = 2.0 * (px / np.tan(px) - 1.0)
    series = -2.0 * px**2 / 3.0 - 2.0 * px**4 / 45.0
    return np.where(px < 1e-3, series, exact)


def measurement_tilt(
    freq: np.ndarray, n_avg: int, frame_dt: float, speed: float, box: float = BOX
) -> np.ndarray:
    """Local log-log slope the box and the time average impose on a spectrum at ``freq``.

    Both are boxcars (durations b / v and n_avg dt), so the slope added is the sum of two
    2 (pi x cot(pi x) - 1) terms; it is 0 at low frequency and diverges at the first cut-off.
    """
    f = np.asarray(freq, np.float64)
    return _boxcar_tilt(f * n_avg * frame_dt) + _boxcar_tilt(f * box / abs(speed))


def propose_band(
    spectrum: Spectrum,
    n_avg: int,
    frame_dt: float,
    speed: float,
    box: float = BOX,
    max_tilt: float = 0.1,
    min_bin: int = 3,
) -> Band:
    """A band below both cut-offs: from ``min_bin`` bins up to where the filters tilt the slope
    by ``max_tilt`` (and at most half the series' Nyquist frequency, against aliasing)."""
    f_avg, f_cross = cutoffs(n_avg, frame_dt, speed, box)
    top = min(f_avg, f_cross)
    f_hi = brentq(
        lambda f: float(measurement_tilt(f, n_avg, frame_dt, speed, box)) + max_tilt,
        1e-9 * top,
        0.999 * top,
    )
    f_hi = min(f_hi, 0.5 * spectrum.nyquist)
    f_lo = min_bin * spectrum.df
    if f_lo >= f_hi:
        raise ValueError(
            f"no band below the cut-offs: bin {min_bin} is at {f_lo:.4g} Hz but the measurement "
            f"tilts the spectrum by {max_tilt} at {f_hi:.4g} Hz; use segments longer than "
            f"{min_bin / f_hi:.4g} s"
        )
    return Band(float(f_lo), float(f_hi), float(f_avg), float(f_cross))


# -- shot-noise null model -------------------------------------------------------------------
def crossing_rate(mean_count: float, speed: float | np.ndarray, box: float = BOX) -> float:
    """Rate (1/s) at which independent particles must cross a box to hold ``mean_count`` on
    average at ``speed``: each stays box / speed, so rate = mean_count / mean(box / speed)
    (with one speed, mean_count speed / box)."""
    return float(mean_count / np.mean(box / np.abs(np.asarray(speed, float))))


def shot_noise_density(
    rate: float,
    speed: float | np.ndarray,
    n_frames: int,
    frame_dt: float,
    *,
    centre: complex = 6j,
    box: float = BOX,
    n_avg: int = N_AVG,
    stride: int | None = None,
    seed: int | np.random.Generator | None = None,
) -> DensitySeries:
    """Independent particles crossing the probe box downwards (Poisson arrivals at ``rate``),
    counted by the same ``BoxGrid`` and averaged by the same ``WindowMean``. ``speed`` is one
    speed or a sample of measured speeds, each particle taking one drawn from it (a single
    speed puts notches at multiples of speed / box that real flows do not have)."""
    rng = np.random.default_rng(seed)
    grid = BoxGrid.probe(centre, box)
    speeds = np.abs(np.atleast_1d(np.asarray(speed, float)))
    if not (len(speeds) and speeds.min() > 0):
        raise ValueError("the null model needs speeds > 0")
    longest = box / speeds.min()
    duration = n_frames * frame_dt
    n = rng.poisson(rate * (duration + longest))
    v = speeds[rng.integers(0, len(speeds), n)] if len(speeds) > 1 else np.full(n, speeds[0])
    stay = box / v
    t_in = np.sort(rng.uniform(-longest, duration, n))  # times they cross the top edge
    x = grid.x0 + box * rng.uniform(0.0, 1.0, n)
    y_top = grid.y0 + box
    first = np.maximum(np.ceil(t_in / frame_dt), 0).astype(np.int64)
    last = np.minimum(np.floor((t_in + stay) / frame_dt) + 1, n_frames - 1).astype(np.int64)
    length = np.maximum(last - first + 1, 0)
    counts = np.zeros((n_frames, 1, 1), np.int64)
    ends = np.cumsum(length)
    total = int(ends[-1]) if n else 0
    cuts = np.searchsorted(ends, np.arange(_PAIRS_PER_CHUNK, total, _PAIRS_PER_CHUNK))
    for chunk in np.split(np.arange(n), cuts):  # bounded memory: a loop over chunks only
        if chunk.size == 0:
            continue
        lc = length[chunk]
        pid = np.repeat(chunk, lc)
        frame = first[pid] + (np.arange(lc.sum()) - np.repeat(np.cumsum(lc) - lc, lc))
        pos = x[pid] + 1j * (y_top - v[pid] * (frame * frame_dt - t_in[pid]))
        counts += grid.counts(pos, frame=frame, n_frames=n_frames)
    window = WindowMean(n_avg, stride)
    window.extend(counts)
    return DensitySeries(
        window.means, window.centres, window.n_avg, window.stride, "particles per box", grid.area
    )


def shot_noise_psd(
    freq: np.ndarray, rate: float, speed: float, n_avg: int, frame_dt: float, box: float = BOX
) -> np.ndarray:
    """Analytic one-sided PSD of the null model (Campbell's theorem, before sampling):
    2 rate tau^2 sinc^2(f tau) sinc^2(f n_avg dt), with tau = box / speed."""
    f = np.asarray(freq, float)
    tau = box / abs(speed)
    return 2.0 * rate * tau**2 * np.sinc(f * tau) ** 2 * np.sinc(f * n_avg * frame_dt) ** 2


def shot_noise_spectrum(
    rate: float,
    speed: float | np.ndarray,
    n_frames: int,
    frame_dt: float,
    *,
    n_segments: int = 4,
    window: str = "hann",
    detrend: Detrend = "constant",
    centre: complex = 6j,
    box: float = BOX,
    n_avg: int = N_AVG,
    stride: int | None = None,
    seed: int | np.random.Generator | None = None,
) -> Spectrum:
    """Spectrum of ``shot_noise_density``, computed like the measured one (same segments/window)."""
    series = shot_noise_density(
        rate,
        speed,
        n_frames,
        frame_dt,
        centre=centre,
        box=box,
        n_avg=n_avg,
        stride=stride,
        seed=seed,
    )
    return power_spectrum(
        series.probe(), series.sample_interval(frame_dt), n_segments, window, detrend
    )
