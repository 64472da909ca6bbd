"""The two laws proposed for the mean avalanche size <s> against the outlet D, each fitted
by maximum likelihood to every avalanche (geometric about its outlet's mean, as when each
passing particle clogs the outlet with probability 1/<s>) and compared by Akaike's
criterion:

- a critical outlet D_c where the mean diverges, <s> = A (D_c - D)^-gamma (Zuriguel et al.
  2005, Janda et al. 2008), D_c sought up to ``FAR`` outlet ranges past the largest outlet
  (``at_bound`` when the best fit lies there: then the data show no divergence in reach);
- no critical outlet, <s> = A exp(a D^2) (Thomas & Durian 2015).

Each fit also gives its deviance from the saturated model (every outlet its own mean), a
chi-squared goodness of fit on (outlets - parameters) degrees of freedom.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize, stats

POWER, EXPONENTIAL = "power", "exp_d2"
FAR = 20.0  # the power law's D_c is sought up to this many outlet ranges past the largest
MAX_GAMMA = 100.0  # and its exponent up to this: beyond both it only mimics an exponential
FORMS = {
    POWER: "<s> = A (D_c - D)^-gamma",
    EXPONENTIAL: "<s> = A exp(a D^2)",
}


def _log_likelihood(mean: np.ndarray, n: np.ndarray, total: np.ndarray) -> float:
    """Geometric log-likelihood of ``n`` sizes summing to ``total`` per outlet, means ``mean``."""
    p = np.clip(1.0 / np.maximum(mean, 1.0), 1e-300, 1.0 - 1e-15)
    return float(np.sum(n * np.log(p) + (total - n) * np.log1p(-p)))


@dataclass(frozen=True)
class LawFit:
    """One law's maximum-likelihood fit: its parameters and their errors (from the curvature
    of the likelihood), the log-likelihood, AIC, and the goodness of fit."""

    form: str
    params: dict[str, float]
    errors: dict[str, float | None]
    log_likelihood: float
    k: int
    deviance: float
    dof: int
    p_value: float | None
    at_bound: bool = False  # the best fit lies on the edge of the searched range

    @property
    def aic(self) -> float:
        return 2 * self.k - 2 * self.log_likelihood

    def to_dict(self) -> dict[str, Any]:
        return {
            "form": FORMS[self.form],
            "params": self.params,
            "errors": {k: None if v is None else float(v) for k, v in self.errors.items()},
            "log_likelihood": self.log_likelihood,
            "parameters": self.k,
            "aic": self.aic,
            "deviance": self.deviance,
            "dof": self.dof,
            "p_value": self.p_value,
            "at_bound": self.at_bound,
        }


def _hessian(f: Callable[[np.ndarray], float], x: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """The matrix of second derivatives of ``f`` at ``x`` by central differences."""
    k = len(x)
    out = np.empty((k, k))
    for i in range(k):  # a loop over the two or three parameters
        for j in range(k):
            ei, ej = np.eye(k)[i] * h, np.eye(k)[j] * h
            out[i, j] = (f(x + ei + ej) - f(x + ei - ej) - f(x - ei + ej) + f(x - ei - ej)) / (
                4 * h * h
            )
    return out


def _errors(f: Callable[[np.ndarray], float], x: np.ndarray) -> np.ndarray:
    """Standard errors of the parameters ``x`` that minimise the negative log-likelihood f."""
    try:
        cov = np.linalg.inv(_hessian(f, x))
    except np.linalg.LinAlgError:
        return np.full(len(x), math.nan)
    diag = np.diag(cov)
    return np.where(diag > 0, np.sqrt(np.abs(diag)), math.nan)


def _fit(
    mean_of: Callable[[np.ndarray, np.ndarray], np.ndarray],
    starts: list[np.ndarray],
    outlets: np.ndarray,
    n: np.ndarray,
    total: np.ndarray,
) -> tuple[np.ndarray, float, np.ndarray, int]:
    """The best of Nelder-Mead minimisations from ``starts``: (x, -log L, errors of x, dof)."""

    def loss(x: np.ndarray) -> float:
        with np.errstate(over="ignore", invalid="ignore"):
            means = mean_of(x, outlets)
        if not np.isfinite(means).all():
            return 1e300
        return -_log_likelihood(means, n, total)

    best = min(
        (
            optimize.minimize(
                loss,
                x0,
                method="Nelder-Mead",
                options={"xatol": 1e-9, "fatol": 1e-9, "maxiter": 4000},
            )
            for x0 in starts
        ),
        key=lambda r: r.fun,
    )
    return best.x, float(best.fun), _errors(loss, best.x), len(outlets) - len(best.x)


def _goodness(
    log_l: float, n: np.ndarray, total: np.ndarray, dof: int
) -> tuple[float, float | None]:
    """(deviance from the saturated model, its chi-squared p-value; None without dof)."""
    saturated = _log_likelihood(total / n, n, total)
    deviance = max(2.0 * (saturated - log_l), 0.0)
    return deviance, (float(stats.chi2.sf(deviance, dof)) if dof > 0 else None)


def fit_power(outlets: np.ndarray, n: np.ndarray, total: np.ndarray) -> LawFit:
    """<s> = A (D_c - D)^-gamma, with D_c above the largest outlet."""
    top = float(outlets.max())
    span = float(np.ptp(outlets)) or 1.0
    far = math.log(FAR * span)  # D_c no further than FAR spans beyond the largest outlet

    def mean_of(x: np.ndarray, D: np.ndarray) -> np.ndarray:
        if x[1] > far or x[2] > math.log(MAX_GAMMA):
            return np.full(len(D), np.nan)  # outside the searched range: refused by the loss
        gap = top + math.exp(x[1]) - D
        return np.asarray(np.exp(x[0] - math.exp(x[2]) * np.log(np.maximum(gap, 1e-300))))

    starts = [
        np.array([math.log(float(np.mean(total / n))), math.log(span * f), math.log(g)])
        for f in (0.2, 2.0)
        for g in (1.0, 3.0)
    ]
    x, loss, err, dof = _fit(mean_of, starts, outlets, n, total)
    deviance, p = _goodness(-loss, n, total, dof)
    d_c, gamma, a = top + math.exp(x[1]), math.exp(x[2]), math.exp(x[0])
    return LawFit(
        POWER,
        {"A": a, "D_c": d_c, "gamma": gamma},
        {"A": a * err[0], "D_c": math.exp(x[1]) * err[1], "gamma": gamma * err[2]},
        -loss,
        3,
        deviance,
        dof,
        p,
        at_bound=bool(x[1] > far - 1e-3 or x[2] > math.log(MAX_GAMMA) - 1e-3),
    )


def fit_exponential(outlets: np.ndarray, n: np.ndarray, total: np.ndarray) -> LawFit:
    """<s> = A exp(a D^2)."""

    def mean_of(x: np.ndarray, D: np.ndarray) -> np.ndarray:
        return np.asarray(np.exp(x[0] + x[1] * D**2))

    slope = np.polyfit(outlets**2, np.log(total / n), 1) if len(outlets) > 1 else (0.0, 0.0)
    starts = [np.array([slope[1], slope[0]]), np.array([0.0, 0.1])]
    x, loss, err, dof = _fit(mean_of, starts, outlets, n, total)
    deviance, p = _goodness(-loss, n, total, dof)
    return LawFit(
        EXPONENTIAL,
        {"A": math.exp(x[0]), "a": float(x[1])},
        {"A": math.exp(x[0]) * err[0], "a": float(err[1])},
        -loss,
        2,
        deviance,
        dof,
        p,
    )


def mean_size(form: str, params: dict[str, float], D: np.ndarray | float) -> np.ndarray:
    """A fitted law's mean avalanche at outlets ``D`` (``params`` as ``LawFit.params``);
    the power law is infinite at and past its D_c."""
    D = np.asarray(D, float)
    with np.errstate(divide="ignore"):
        if form == POWER:
            gap = params["D_c"] - D
            return np.where(gap > 0, params["A"] * np.abs(gap) ** -params["gamma"], np.inf)
        return np.asarray(params["A"] * np.exp(params["a"] * D**2))


def compare_laws(outlets: np.ndarray, sizes: list[np.ndarray]) -> dict[str, Any]:
    """Both laws fitted to the avalanche ``sizes`` at each of ``outlets``, and which the data
    prefer: the lower AIC, by how much, and the Akaike weight of the preferred law (its
    probability of being the better of the two)."""
    outlets = np.asarray(outlets, float)
    n = np.array([len(s) for s in sizes], float)
    total = np.array([float(np.sum(s)) for s in sizes])
    if len(outlets) < 4 or (n == 0).any():
        return {"error": f"needs avalanches at 4 or more outlets (has {int((n > 0).sum())})"}
    fits = {POWER: fit_power(outlets, n, total), EXPONENTIAL: fit_exponential(outlets, n, total)}
    best, other = sorted(fits, key=lambda name: fits[name].aic)
    delta = fits[other].aic - fits[best].aic
    return {
        POWER: fits[POWER].to_dict(),
        EXPONENTIAL: fits[EXPONENTIAL].to_dict(),
        "preferred": best,
        "delta_aic": delta,
        "weight": 1.0 / (1.0 + math.exp(-0.5 * delta)),
        "verdict": verdict(best, delta),
    }


def verdict(best: str, delta_aic: float) -> str:
    """The comparison in words, on Burnham and Anderson's scale of AIC differences."""
    if delta_aic < 2:
        return f"the data cannot tell the two laws apart (delta AIC = {delta_aic:.1f})"
    strength = "strongly " if delta_aic > 10 else ""
    return f"the data {strength}prefer {FORMS[best]} (delta AIC = {delta_aic:.1f})"
