"""One rule for a weighted fit's errors (granflow.analysis.fits.error_scale), applied alike by
the Beverloo fits and a spectrum's log-log slope, and the outlet study's fits without its
smallest outlet."""

from __future__ import annotations

import numpy as np
import pytest

from granflow.analysis.beverloo import RHO, beverloo_law, fit_beverloo
from granflow.analysis.fits import error_scale
from granflow.analysis.spectrum import loglog_fit
from granflow.study.beverloo import beverloo_fits


def test_errors_widen_by_root_chi2_only_where_the_fit_misses_its_errors() -> None:
    assert error_scale(9.0) == 3.0
    assert error_scale(1.0) == error_scale(0.2) == 1.0


def test_a_spectrum_slope_and_a_beverloo_fit_scale_their_errors_by_the_same_rule() -> None:
    f = np.geomspace(0.1, 10.0, 40)
    misses = np.tile([0.3, -0.3], 20)  # log10 power 0.3 off the line, both ways
    power = 10 ** (1.0 - 2.0 * np.log10(f) + misses)
    x = np.log10(f)
    sxx = np.sum((x - x.mean()) ** 2) / 0.1**2  # weights 1 / 0.1^2
    tight = loglog_fit(f, power, 0.1, 10.0, sigma=0.1)  # errors a third of the misses
    chi2 = np.sum((misses - np.polyval(np.polyfit(x, misses, 1), x)) ** 2 / 0.1**2) / 38
    assert tight.stderr == pytest.approx(error_scale(chi2) / np.sqrt(sxx), rel=1e-9)
    wide = loglog_fit(f, power, 0.1, 10.0, sigma=1.0)  # errors wider than the misses
    assert wide.stderr == pytest.approx(1.0 / np.sqrt(np.sum((x - x.mean()) ** 2)), rel=1e-9)
    D = np.array([4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 16.0])
    W = beverloo_law(D, 0.58, 1.4, rho=0.9) + np.tile([1.0, -1.0], 4)[:7]
    fit = fit_beverloo(D, W, np.full(D.size, 0.2), rho=0.9)
    assert fit.error_scale == error_scale(fit.chi2_per_dof) > 1


def test_the_outlet_study_fits_again_without_its_smallest_outlet() -> None:
    rng = np.random.default_rng(2)
    rows = [
        {"hopper.outlet": D, "discharge_rate": float(beverloo_law(D, 0.6, 1.4, RHO) + rng.normal())}
        for D in np.arange(5.0, 13.0)
        for _ in range(4)
    ]
    rows += [{"hopper.outlet": 4.0, "discharge_rate": 0.5 + s} for s in (0.0, 0.1, 0.2)]
    rows.append({"hopper.outlet": 4.0, "discharge_rate": None})  # no steady state: no rate
    (fit,) = beverloo_fits(rows, [], 10.0)
    assert fit["outlet"][0] == 4.0 and fit["rate_seeds"][0] == 3 and fit["rate_seeds"][1] == 4
    rest = fit["without_smallest"]
    assert rest["dropped_outlet"] == 4.0
    (alone,) = beverloo_fits([r for r in rows if r["hopper.outlet"] > 4.0], [], 10.0)
    assert rest["fixed"] == alone["fixed"] and rest["free"] == alone["free"]
    assert rest["fixed"]["chi2_per_dof"] < fit["fixed"]["chi2_per_dof"]  # 4 d0 misses the law
    assert rest["fixed"]["C"] == pytest.approx(0.6, abs=3 * rest["fixed"]["C_err"])
