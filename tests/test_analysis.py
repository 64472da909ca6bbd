"""Analysis library on synthetic input with known answers (densities, spectra, discharge)."""

from __future__ import annotations

import numpy as np
import pytest

from granflow.analysis import (
    BOX,
    BoxGrid,
    DensityAccumulator,
    GaussianField,
    WindowMean,
    axis_density,
    beverloo_law,
    box_density,
    coarse_grained_density,
    crossing_rate,
    cumulative_outflow,
    cutoffs,
    discharge_rate,
    fit_beverloo,
    fit_beverloo_free,
    fit_slope,
    measurement_tilt,
    power_spectrum,
    probe_density,
    propose_band,
    shot_noise_density,
    shot_noise_psd,
    shot_noise_spectrum,
)
from granflow.analysis.beverloo import RHO, K, coefficient


def triangular_lattice(a: float, n: int, origin: complex = 0.0) -> np.ndarray:
    """A triangular lattice of spacing a, 2n x 2n sites around origin; density 2 / (sqrt3 a^2)."""
    i, j = np.meshgrid(np.arange(-n, n), np.arange(-n, n))
    return (origin + a * (i + 0.5 * (j % 2)) + 1j * a * np.sqrt(3) / 2 * j).ravel()


def power_law_noise(n: int, alpha: float, dt: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian noise with spectrum 1/f^alpha (random Fourier amplitudes, Timmer & Koenig 1995)."""
    f = np.fft.rfftfreq(n, dt)
    amp = np.zeros_like(f)
    amp[1:] = f[1:] ** (-alpha / 2)
    z = (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) * amp
    return np.fft.irfft(z, n)


# -- densities ------------------------------------------------------------------------------
def test_commensurate_square_lattice_gives_four_per_box() -> None:
    # spacing b/2 offset by b/4: every box of side b = 1.56 holds exactly 4 centres
    grid = BoxGrid.covering(-8, 8, 0, 12)
    s = BOX / 2
    i, j = np.meshgrid(np.arange(-30, 30), np.arange(-5, 30))
    lattice = (s * (i + 0.5) + 1j * s * (j + 0.5)).ravel()
    series = box_density([lattice] * 100, grid)
    assert series.values.shape == (1, *grid.shape)
    assert np.all(series.values == 4.0)  # exact
    np.testing.assert_allclose(series.per_area, 4.0 / BOX**2, rtol=1e-12)


def test_drifting_triangular_lattice_gives_its_density() -> None:
    a = 1.05
    rho = 2 / (np.sqrt(3) * a * a)
    grid = BoxGrid.covering(-10, 10, -10, 10)
    lattice = triangular_lattice(a, 40)
    drift = (7.3 * a / 100) * np.exp(0.3j)  # moves 7.3 spacings, obliquely, over the window
    series = box_density([lattice + k * drift for k in range(100)], grid, n_avg=100)
    # measured: grid mean off by 0.26%, worst box off by 4.8%
    assert abs(series.per_area.mean() / rho - 1) < 0.01
    assert np.abs(series.per_area / rho - 1).max() < 0.10
    assert abs(series.values.mean() / (rho * BOX**2) - 1) < 0.01


@pytest.mark.parametrize("stride", [1, 7, 100])
def test_incremental_chunked_and_whole_agree(stride: int) -> None:
    rng = np.random.default_rng(3)
    grid = BoxGrid.covering(-4, 4, 0, 8)
    frames = [rng.uniform(-5, 5, n) + 1j * rng.uniform(-1, 9, n) for n in rng.integers(0, 80, 450)]
    whole = box_density(frames, grid, n_avg=100, stride=stride)
    acc = DensityAccumulator(grid, n_avg=100, stride=stride)
    emitted = [m for m in (acc.add(p) for p in frames) if m is not None]
    chunked = WindowMean(100, stride)
    counts = np.array([grid.counts(p) for p in frames])
    for block in np.split(counts, [1, 50, 51, 230, 300]):
        chunked.extend(block)
    # direct windowed means of the counts, the definition
    ends = np.arange(99, 450, stride)
    direct = np.array([counts[e - 99 : e + 1].mean(axis=0) for e in ends])
    assert len(emitted) == len(ends) == len(whole.values)
    np.testing.assert_array_equal(whole.values, direct)  # counts average exactly
    np.testing.assert_array_equal(np.array(emitted), direct)
    np.testing.assert_array_equal(chunked.means, direct)
    np.testing.assert_array_equal(whole.frames, ends - 49.5)


def test_extending_by_whole_windows_is_adding_frame_by_frame() -> None:
    """Whole windows, back to back, leave the window as adding their frames one by one
    does, bit for bit, floats included (other blocks sum in another order: the same means
    for counts, to rounding for floats)."""
    fields = np.random.default_rng(5).normal(3.0, 1.0, (500, 4, 2))
    added, extended = WindowMean(100), WindowMean(100)
    for field in fields:
        added.add(field)
    for block in np.split(fields, [100, 200, 300, 400]):
        extended.extend(block)
    a, b = added.checkpoint_state(), extended.checkpoint_state()
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)


def test_running_mean_of_floats_stays_accurate() -> None:
    x = np.random.default_rng(4).normal(5.0, 1.0, (20_000, 3))
    wm = WindowMean(100, 1)
    for v in x:
        wm.add(v)
    cs = np.concatenate((np.zeros((1, 3)), np.cumsum(x, axis=0)))
    np.testing.assert_allclose(wm.means, (cs[100:] - cs[:-100]) / 100, rtol=1e-12, atol=0)


def test_probe_density_counts_known_occupancy() -> None:
    inside, outside = 0.3 + 6.5j, 0.9 + 6.0j  # the probe spans x in [-0.78, 0.78)
    frames = []
    for k in range(200):
        p = [inside, outside, np.nan + 0j]  # an empty slot is ignored
        if k % 100 < 30:
            p.append(-0.7 + 5.3j)  # a second particle inside for 30 of every 100 frames
        frames.append(np.array(p))
    series = probe_density(frames)
    np.testing.assert_array_equal(series.probe(), [1.3, 1.3])
    np.testing.assert_allclose(series.per_area, 1.3 / BOX**2)
    np.testing.assert_allclose(series.times(2e-4), [49.5 * 2e-4, 149.5 * 2e-4])
    real = probe_density([np.column_stack((f.real, f.imag)) for f in frames])
    np.testing.assert_array_equal(real.probe(), series.probe())  # (N, 2) input works too


@pytest.mark.parametrize(
    "grid",
    [BoxGrid.axis(0.42, 60.0), BoxGrid.covering(-5.0, 5.0, 0.0, 9.0), BoxGrid.probe()],
    ids=["axis", "covering", "probe"],
)
def test_counting_the_particles_near_the_boxes_in_one_pass_counts_every_frame(
    grid: BoxGrid,
) -> None:
    """What the density observer does, counting in one labelled pass only the particles
    whose earlier place lay near the boxes (a different set every few frames), gives frame
    by frame what counting every particle gives: random centres that moved less than the
    margin, some exactly on box edges, empty (NaN) slots and parked particles far away."""
    rng = np.random.default_rng(7)
    lo, hi = grid.bounds()
    n, margin = 400, 0.2
    flat, labels, frames = [], [], []
    for k in range(64):
        if k % 8 == 0:  # the places the particles are measured from, and those near the boxes
            ref = rng.uniform(lo.real - 3, hi.real + 3, n) + 1j * rng.uniform(
                lo.imag - 3, hi.imag + 3, n
            )
            near = np.flatnonzero(
                (ref.real >= lo.real - margin)
                & (ref.real <= hi.real + margin)
                & (ref.imag >= lo.imag - margin)
                & (ref.imag <= hi.imag + margin)
            )
        step = rng.uniform(0, 0.5 * margin, n) * np.exp(2j * np.pi * rng.uniform(size=n))
        frame = ref + step
        on_edges = grid.x0 + grid.box * rng.integers(0, grid.nx + 1, 10)
        frame[near[:10]] = on_edges[: len(near[:10])] + 1j * (
            grid.y0 + grid.box * rng.integers(0, grid.ny + 1, len(near[:10]))
        )
        frame[near[10:15]] = np.nan
        frame[near[15:20]] = 3.0 * rng.integers(0, 1500, len(near[15:20])) - 1e9j
        frames.append(frame)
        flat.append(frame[near])
        labels.append(np.full(len(near), k))
    batched = grid.counts(np.concatenate(flat), np.concatenate(labels), len(frames))
    assert batched.shape == (64, *grid.shape)
    for frame, counts in zip(frames, batched, strict=True):
        np.testing.assert_array_equal(counts, every_particle_counts(grid, frame))
        np.testing.assert_array_equal(grid.counts(frame), counts)
    assert batched.sum() > 64


def every_particle_counts(grid: BoxGrid, p: np.ndarray) -> np.ndarray:
    """The box counts of one frame as they were first written: the centres in a box
    selected, then binned."""
    fx = np.floor((p.real - grid.x0) / grid.box)
    fy = np.floor((p.imag - grid.y0) / grid.box)
    ok = (fx >= 0) & (fx < grid.nx) & (fy >= 0) & (fy < grid.ny)
    flat = fy[ok].astype(np.intp) * grid.nx + fx[ok].astype(np.intp)
    return np.bincount(flat, minlength=grid.nx * grid.ny).reshape(grid.shape)


@pytest.mark.parametrize(("n_avg", "stride"), [(1, 1), (5, 1), (10, 10), (10, 3), (7, 9)])
def test_until_window_end_counts_the_frames_to_the_next_window(n_avg: int, stride: int) -> None:
    window = WindowMean(n_avg, stride)
    for _ in range(40):
        ahead = window.until_window_end()
        means = [window.add(np.ones(1)) for _ in range(ahead)]
        assert all(m is None for m in means[:-1]) and means[-1] is not None


def test_axis_space_time_puts_each_particle_in_its_row() -> None:
    rows = BoxGrid.axis(0.0, 10 * BOX).y_centres
    assert len(rows) == 10
    # frame k holds one particle on the axis in row k % 10, plus one off the axis (x = 2)
    frames = [np.array([0.1 + 1j * rows[k % 10], 2.0 + 1j * rows[k % 10]]) for k in range(40)]
    st = axis_density(frames, 0.0, 10 * BOX, n_avg=10).space_time()
    assert st.shape == (10, 4)
    np.testing.assert_array_equal(st, np.full((10, 4), 0.1))


def test_gaussian_area_fraction_of_a_lattice() -> None:
    a, d = 1.05, 0.9
    phi_exact = (np.pi * d * d / 4) * 2 / (np.sqrt(3) * a * a)
    lattice = triangular_lattice(a, 40)
    field = GaussianField.on_grid(BoxGrid.covering(-10, 10, -10, 10), sigma=a)
    series = coarse_grained_density([lattice] * 3, field, [np.full(lattice.size, d)] * 3, n_avg=3)
    assert series.unit == "area fraction"
    # measured: worst point off by 2.2e-4 (from the kernel's cut at 4 sigma)
    np.testing.assert_allclose(series.values[0], phi_exact, rtol=1e-3)


def test_gaussian_field_integrates_to_particle_area() -> None:
    rng = np.random.default_rng(5)
    pos = rng.uniform(-3, 3, 20) + 1j * rng.uniform(-3, 3, 20)
    diam = rng.uniform(0.8, 1.2, 20)
    h = 0.05
    xs = np.arange(-10, 10, h) + h / 2
    phi = GaussianField(xs[None, :] + 1j * xs[:, None], sigma=0.7)(pos, diam)
    # measured: relative error 5e-7
    assert abs(phi.sum() * h * h / np.sum(np.pi * diam**2 / 4) - 1) < 1e-5


# -- spectra --------------------------------------------------------------------------------
def test_white_noise_psd_level() -> None:
    dt, sigma = 0.02, 1.7
    x = np.random.default_rng(6).normal(0.0, sigma, 4 * 8192)
    sp = power_spectrum(x, dt, n_segments=4)
    assert sp.freq[0] == pytest.approx(sp.df) and sp.freq[-1] == pytest.approx(sp.nyquist)
    # one-sided: P = 2 sigma^2 dt; measured 0.16% off
    assert np.mean(sp.power) == pytest.approx(2 * sigma**2 * dt, rel=0.03)
    assert sp.bin_correlation == pytest.approx(1 + 2 * (4 / 9 + 1 / 36))  # Hann neighbours


@pytest.mark.parametrize("alpha", [1.0, 2.7])
def test_power_law_slope_within_its_error(alpha: float) -> None:
    dt = 0.02
    x = power_law_noise(4 * 4096, alpha, dt, np.random.default_rng(7))
    sp = power_spectrum(x, dt, n_segments=4)
    fit = fit_slope(sp, 3 * sp.df, 10.0)
    # over 400 seeds: slope scatter 0.026, mean stderr 0.027; this seed: 2.85 stderr off
    assert fit.stderr < 0.05
    assert abs(fit.slope + alpha) < 3 * fit.stderr
    assert fit.alpha == pytest.approx(alpha, abs=0.1)


def test_slope_stderr_is_calibrated() -> None:
    dt, alpha = 0.02, 2.7
    hits1 = hits2 = 0
    n = 200
    for seed in range(n):
        x = power_law_noise(4 * 2048, alpha, dt, np.random.default_rng(1000 + seed))
        sp = power_spectrum(x, dt, n_segments=4)
        fit = fit_slope(sp, 3 * sp.df, 10.0)
        err = abs(fit.slope + alpha)
        hits1 += err < fit.stderr
        hits2 += err < 2 * fit.stderr
    # Gaussian errors: 68% and 95% (binomial scatter 3% and 1.5%); measured 66% and 96%
    assert 0.58 <= hits1 / n <= 0.82
    assert hits2 / n >= 0.90


def test_rectangular_window_flattens_a_steep_spectrum() -> None:
    dt = 0.02
    x = power_law_noise(4 * 4096, 2.7, dt, np.random.default_rng(8))
    hann = fit_slope(power_spectrum(x, dt, window="hann"), 0.1, 10.0)
    box = fit_slope(power_spectrum(x, dt, window="boxcar"), 0.1, 10.0)
    # leakage makes a rectangular window read ~1/f^2: measured -1.98 +/- 0.003, Hann -2.66 +/- 0.03
    assert box.slope > -2.3
    assert abs(hann.slope + 2.7) < 3 * hann.stderr


def test_propose_band_lies_below_both_cutoffs() -> None:
    frame_dt, n_avg, speed = 2e-4, 100, 5.0
    f_avg, f_cross = cutoffs(n_avg, frame_dt, speed)
    assert (f_avg, f_cross) == pytest.approx((50.0, speed / BOX))
    x = np.random.default_rng(9).normal(size=4 * 20_000)
    sp = power_spectrum(x, n_avg * frame_dt)
    band = propose_band(sp, n_avg, frame_dt, speed, max_tilt=0.1)
    assert band.f_hi < 0.2 * min(f_avg, f_cross)
    assert float(measurement_tilt(band.f_hi, n_avg, frame_dt, speed)) == pytest.approx(-0.1)
    assert band.f_lo == pytest.approx(3 * sp.df) and band.decades > 1
    with pytest.raises(ValueError, match="no band"):
        propose_band(power_spectrum(x[:400], n_avg * frame_dt), n_avg, frame_dt, speed)


def test_shot_noise_null_model_is_flat_below_its_cutoffs() -> None:
    frame_dt, n_avg, speed, mean_count = 2e-3, 10, 5.0, 2.0
    rate = crossing_rate(mean_count, speed)
    series = shot_noise_density(rate, speed, 600_000, frame_dt, n_avg=n_avg, seed=10)
    # the mean of a series of duration T scatters by sqrt(P(0) / 2T) = 0.023 here; measured 2.056
    mean_sd = np.sqrt(2 * rate * (BOX / speed) ** 2 / (2 * 600_000 * frame_dt))
    assert abs(series.probe().mean() - mean_count) < 4 * mean_sd
    sp = shot_noise_spectrum(rate, speed, 600_000, frame_dt, n_avg=n_avg, seed=10)
    np.testing.assert_array_equal(sp.power, power_spectrum(series.probe(), 0.02).power)
    band = propose_band(sp, n_avg, frame_dt, speed)
    fit = fit_slope(sp, band.f_lo, band.f_hi)
    # over 30 seeds: slope 0.02 (scatter 0.09, stderr 0.086) over 1.6 decades, level 0.99 of
    # Campbell's 2 rate tau^2 (scatter 0.067)
    assert fit.stderr < 0.12
    assert abs(fit.slope) < 3 * fit.stderr
    inband = (sp.freq >= band.f_lo) & (sp.freq <= band.f_hi)
    level = sp.power[inband].mean()
    assert level == pytest.approx(2 * rate * (BOX / speed) ** 2, rel=0.25)
    assert level == pytest.approx(
        shot_noise_psd(sp.freq[inband], rate, speed, n_avg, frame_dt).mean(), rel=0.25
    )
    # above the box-crossing frequency the measurement alone kills the spectrum
    above = (sp.freq > 2 * band.f_cross) & (sp.freq < 4 * band.f_cross)
    assert sp.power[above].mean() < 0.02 * level


# -- discharge ------------------------------------------------------------------------------
def test_constant_rate_events_give_that_rate() -> None:
    rate = 42.0
    times = 3.0 + np.arange(2000) / rate
    t, n = cumulative_outflow(times[::-1])
    np.testing.assert_array_equal(t, times)
    np.testing.assert_array_equal(n, np.arange(1, 2001))
    np.testing.assert_array_equal(cumulative_outflow(times, t=[0.0, 3.0, 3.01])[1], [0, 1, 1])
    fit = discharge_rate(times, 5.0, 45.0)
    # measured: relative error 5e-6, Fano factor 0 (a regular outflow)
    assert fit.rate == pytest.approx(rate, rel=1e-3)
    assert fit.stderr < 1e-2 * rate
    assert fit.fano < 0.05


def test_poisson_outflow_rate_within_its_error() -> None:
    rate, span = 40.0, 200.0
    rng = np.random.default_rng(11)
    times = np.sort(rng.uniform(0, span, rng.poisson(rate * span)))
    fit = discharge_rate(times, 0.0, span)
    expected_se = np.sqrt(1.2 * rate / span)  # slope of a Poisson staircase
    # measured: 39.63 +/- 0.46 (0.95 of expected_se), Fano factor 0.90
    assert abs(fit.rate - rate) < 3 * fit.stderr
    assert fit.stderr == pytest.approx(expected_se, rel=0.4)
    assert 0.5 < fit.fano < 1.6


def test_window_excludes_start_up_and_counts_multi_particle_events() -> None:
    # no outflow for 10 s, then 30 particles/s in events of 2 particles at 15 events/s
    times = 10.0 + np.arange(900) / 15.0
    full = discharge_rate(times, 0.0, 70.0, counts=np.full(900, 2))
    steady = discharge_rate(times, 12.0, 68.0, counts=np.full(900, 2))
    assert steady.rate == pytest.approx(30.0, rel=1e-3)
    assert full.rate < 0.97 * 30.0  # the transient biases it: measured 28.3


def test_beverloo_fit_recovers_known_constants() -> None:
    C, k = 0.58, 1.4
    D = np.array([4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 16.0])
    W = beverloo_law(D, C, k, rho=0.9)
    exact = fit_beverloo(D, W, rho=0.9)
    assert exact.C == pytest.approx(C, rel=1e-6) and exact.k == pytest.approx(k, rel=1e-6)
    rng = np.random.default_rng(12)
    W_err = 0.02 * W
    noisy = fit_beverloo(D, W + W_err * rng.standard_normal(D.size), W_err, rho=0.9)
    assert abs(noisy.C - C) < 3 * noisy.C_err and abs(noisy.k - k) < 3 * noisy.k_err
    assert noisy.C_err < 0.1 * C and noisy.k_err < 0.3


def test_beverloo_errors_are_scaled_by_root_chi2_where_the_law_misses_the_errors() -> None:
    D = np.array([4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 16.0])
    W = beverloo_law(D, 0.58, 1.4, rho=0.9) + np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    for fit in (fit_beverloo, fit_beverloo_free):
        honest = fit(D, W, np.full(D.size, 2.0), rho=0.9)  # errors wider than the misses
        assert honest.chi2_per_dof < 1 and honest.error_scale == 1.0
        tight = fit(D, W, np.full(D.size, 0.2), rho=0.9)  # ten times too small
        assert tight.chi2_per_dof > 1
        assert tight.error_scale == pytest.approx(np.sqrt(tight.chi2_per_dof))
        # equal weights scaled by the misses: the errors of a fit to the scatter alone
        unweighted = fit(D, W, rho=0.9)
        assert tight.C_err == pytest.approx(unweighted.C_err, rel=1e-4)
        assert tight.k_err == pytest.approx(unweighted.k_err, rel=1e-4)
        assert tight.C == pytest.approx(honest.C) and tight.k == pytest.approx(honest.k)
    unweighted = fit_beverloo(D, W, rho=0.9)
    assert unweighted.chi2_per_dof is None and unweighted.error_scale == 1.0
    assert "chi2_per_dof" not in unweighted.to_dict() and "beta" not in unweighted.to_dict()
    assert set(fit_beverloo_free(D, W, np.full(D.size, 0.2), rho=0.9).to_dict()) == {
        "C",
        "k",
        "beta",
        "C_err",
        "k_err",
        "beta_err",
        "chi2_per_dof",
        "error_scale",
    }


def test_one_run_gives_c_at_the_usual_k() -> None:
    rate = float(beverloo_law(8.0, 0.6, K, RHO, g=10.0))
    assert coefficient(rate, 8.0, RHO, 10.0) == pytest.approx(0.6)
    assert coefficient(rate, K, RHO, 10.0) is None  # no wider than k d: no C


def test_beverloo_vanishes_below_k_d() -> None:
    W = beverloo_law([1.0, 1.5, 2.5], C=0.6, k=1.5, rho=1.0, g=10.0)
    assert W[0] == 0.0 and W[1] == 0.0
    assert W[2] == pytest.approx(0.6 * np.sqrt(10.0))


def test_a_slope_needs_a_decade_and_twenty_bins() -> None:
    from granflow.analysis.spectrum import Band, band_edge_error, measurable

    dt = 0.02
    x = power_law_noise(4 * 4096, 2.0, dt, np.random.default_rng(9))
    sp = power_spectrum(x, dt, n_segments=4)  # df = 0.0122 Hz
    wide = Band(3 * sp.df, 5.0, 10.0, 5.0)
    assert measurable(sp, wide) is None
    narrow = Band(3 * sp.df, 0.2, 10.0, 0.2)  # 1.2 decades but only 14 bins
    why = measurable(sp, narrow)
    assert why is not None and "not measurable at this duration" in why and "14 bins" in why
    # moving the band's edges moves a true power law's slope by about its error, no more
    fit = fit_slope(sp, wide.f_lo, wide.f_hi)
    assert band_edge_error(sp, wide) < 4 * fit.stderr


def test_the_null_model_with_a_spread_of_speeds_has_no_notches() -> None:
    """One speed leaves zeros at multiples of v / b; speeds drawn from a spread fill them,
    and the mean count stays rate * mean(b / v)."""
    dt, n = 2e-4, 400_000
    speeds = np.random.default_rng(3).uniform(4.0, 12.0, 500)
    rate = crossing_rate(1.5, speeds)
    assert rate == pytest.approx(1.5 / np.mean(BOX / speeds))
    spread = shot_noise_spectrum(rate, speeds, n, dt, n_avg=100, stride=100, seed=4)
    single = shot_noise_spectrum(crossing_rate(1.5, 8.0), 8.0, n, dt, n_avg=100, stride=100, seed=4)
    notch = 8.0 / BOX  # the first zero of one speed's transit boxcar
    near = (single.freq > 0.8 * notch) & (single.freq < 1.2 * notch)
    dip_single = single.power[near].min() / np.median(single.power[single.freq < 0.5 * notch])
    dip_spread = spread.power[near].min() / np.median(spread.power[spread.freq < 0.5 * notch])
    assert dip_spread > 5 * dip_single
    series = shot_noise_density(rate, speeds, n, dt, n_avg=100, stride=100, seed=5).probe()
    assert series.mean() == pytest.approx(1.5, rel=0.05)


def test_a_probe_that_stays_empty_gives_no_spectrum_and_says_why() -> None:
    """A wide flat hopper (fig4 without static friction) drains below the probe box, 6 d0 up:
    over the steady window the probe holds nothing, every bin of its spectrum is 0, and the
    analysis says so instead of failing the run."""
    from granflow.analysis.report import _spectrum

    t = np.arange(0.0, 8.0, 0.02)
    out, arrays = _spectrum(t, np.zeros_like(t), np.empty(0), 100, 2e-4, 1)
    assert out["spectrum_slope"] is None
    assert "never varies" in out["spectrum_note"]
    assert "spectrum_slope_all_bins" not in out and "spectrum_f" in arrays
