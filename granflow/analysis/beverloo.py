"""The 2D Beverloo law W = C ρ √g (D − k d)^{3/2} and its fits, for every part that uses it:
one run's C at the usual k (``analyze``), a study's outlet grid fitted with the exponent
fixed and free (``beverloo.json``), the paper's claim and the plots.

With ρ in particles per d0² the rate W is in particles per second (paper units: d0 = 1,
g = 10). ``RHO`` is the density of a dense random packing (packing fraction 0.82).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import curve_fit

from .fits import error_scale

RHO = 0.82 / (math.pi / 4)  # particles per d0^2 of a dense random packing
K = 1.5  # the usual k of (D - k d), for the C of one run
EXPONENT = 1.5


def beverloo_law(
    outlet: ArrayLike,
    C: float,
    k: float,
    rho: float = 1.0,
    g: float = 10.0,
    d: float = 1.0,
    beta: float = EXPONENT,
) -> NDArray[np.float64]:
    """W = C rho sqrt(g) (D - k d)^beta, zero where D <= k d; beta = 3/2 is Beverloo's."""
    D = np.asarray(outlet, np.float64)
    rate: NDArray[np.float64] = C * rho * np.sqrt(g) * np.clip(D - k * d, 0.0, None) ** beta
    return rate


def coefficient(
    rate: float, outlet: float, rho: float = RHO, g: float = 10.0, k: float = K, d: float = 1.0
) -> float | None:
    """The C with which the law at the given k gives ``rate`` at ``outlet`` (one run's C);
    None where the outlet is no wider than k d."""
    unit = float(beverloo_law(outlet, 1.0, k, rho, g, d))
    return rate / unit if unit > 0 else None


@dataclass(frozen=True)
class BeverlooFit:
    """Fitted constants and their standard errors; ``beta_err`` is None where the exponent
    was fixed at 3/2. ``chi2_per_dof`` (None for an unweighted fit) says how well the law
    fits the rates given their errors; ``error_scale`` is what the errors were scaled by."""

    C: float
    k: float
    beta: float
    C_err: float
    k_err: float
    beta_err: float | None
    chi2_per_dof: float | None
    error_scale: float
    covariance: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        """The numbers as ``beverloo.json`` holds them (the exponent only where it was free;
        chi2_per_dof only where the fit was weighted)."""
        out: dict[str, Any] = {"C": self.C, "k": self.k, "C_err": self.C_err, "k_err": self.k_err}
        if self.beta_err is not None:
            out.update(beta=self.beta, beta_err=self.beta_err)
        if self.chi2_per_dof is not None:
            out.update(chi2_per_dof=self.chi2_per_dof, error_scale=self.error_scale)
        return out

    def __str__(self) -> str:
        text = f"C = {self.C:.4g} +/- {self.C_err:.2g}, k = {self.k:.4g} +/- {self.k_err:.2g}"
        if self.beta_err is not None:
            text += f", beta = {self.beta:.4g} +/- {self.beta_err:.2g}"
        return text


def _fit(
    D: np.ndarray,
    W: np.ndarray,
    rate_err: np.ndarray | None,
    model: Any,
    p0: tuple[float, ...],
    **bounds: Any,
) -> tuple[np.ndarray, np.ndarray, float | None, float]:
    """Least squares of ``model``: the parameters, their covariance, chi2 per degree of
    freedom (weighted fits) and the factor the covariance's errors were scaled by."""
    sigma = None if rate_err is None else np.asarray(rate_err, float).ravel()
    popt, pcov = curve_fit(
        model, D, W, p0=p0, sigma=sigma, absolute_sigma=sigma is not None, **bounds
    )
    if sigma is None:  # the errors come from the scatter about the law already
        return popt, pcov, None, 1.0
    dof = max(D.size - popt.size, 1)
    chi2 = float((((W - model(D, *popt)) / sigma) ** 2).sum() / dof)
    scale = error_scale(chi2)
    return popt, pcov * scale**2, chi2, scale


def fit_beverloo(
    outlet: np.ndarray,
    rate: np.ndarray,
    rate_err: np.ndarray | None = None,
    rho: float = 1.0,
    g: float = 10.0,
    d: float = 1.0,
) -> BeverlooFit:
    """Fit C and k of the 2D Beverloo law to (D, W) pairs, weighted by ``rate_err`` if given.

    Starts from the straight line W^(2/3) = (C rho sqrt g)^(2/3) (D - k d), then least
    squares. A weighted fit's errors come from ``rate_err``, scaled by ``fits.error_scale``
    (sqrt(chi2/dof) where chi2/dof > 1): the law missing the rates by more than their errors
    widens the constants' errors, never narrows them. On rates the law itself gives, the fit
    returns its constants:

    >>> D = np.array([4.0, 6.0, 8.0, 10.0])
    >>> fit = fit_beverloo(D, beverloo_law(D, C=0.6, k=1.5))
    >>> round(fit.C, 6), round(fit.k, 6)
    (0.6, 1.5)
    """
    D = np.asarray(outlet, float).ravel()
    W = np.asarray(rate, float).ravel()
    if D.size < 3 or D.size != W.size:
        raise ValueError("need at least three (D, W) pairs of equal length")
    a, b = np.polyfit(D, np.clip(W, 0.0, None) ** (2.0 / 3.0), 1)
    if not a > 0:
        raise ValueError("the rate does not grow with the outlet width")
    p0 = (a**1.5 / (rho * np.sqrt(g)), -b / (a * d))

    def model(x: np.ndarray, C: float, k: float) -> np.ndarray:
        return beverloo_law(x, C, k, rho, g, d)

    popt, pcov, chi2, scale = _fit(D, W, rate_err, model, p0)
    err = np.sqrt(np.diag(pcov))
    C, k = (float(v) for v in popt)
    return BeverlooFit(C, k, EXPONENT, float(err[0]), float(err[1]), None, chi2, scale, pcov)


def fit_beverloo_free(
    outlet: np.ndarray,
    rate: np.ndarray,
    rate_err: np.ndarray | None = None,
    rho: float = 1.0,
    g: float = 10.0,
    d: float = 1.0,
) -> BeverlooFit:
    """Fit C, k and the exponent beta (3/2 in Beverloo's law) to (D, W) pairs, starting from
    the fit with beta = 3/2; needs at least four pairs. Its errors are scaled as
    ``fit_beverloo``'s are."""
    D = np.asarray(outlet, float).ravel()
    W = np.asarray(rate, float).ravel()
    if D.size < 4:
        raise ValueError("need at least four (D, W) pairs to fit the exponent too")
    start = fit_beverloo(D, W, rate_err, rho, g, d)

    def model(x: np.ndarray, C: float, k: float, beta: float) -> np.ndarray:
        return beverloo_law(x, C, k, rho, g, d, beta)

    bounds = ([0.0, -np.inf, 0.1], [np.inf, D.min() / d - 1e-6, 10.0])
    popt, pcov, chi2, scale = _fit(D, W, rate_err, model, (start.C, start.k, 1.5), bounds=bounds)
    C, k, beta = (float(v) for v in popt)
    C_err, k_err, beta_err = (float(e) for e in np.sqrt(np.diag(pcov)))
    return BeverlooFit(C, k, beta, C_err, k_err, beta_err, chi2, scale, pcov)
