"""Analysis of runs from plain arrays: local densities, spectra, discharge and the holes of
the density waves.

Everything takes numpy arrays (positions per frame, event times), so the same functions serve a
live run and a recorded one. Names load on first use: a run that only measures densities does
not import the spectral and fitting code (scipy.signal, scipy.optimize).
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "density": [
        "BOX",
        "N_AVG",
        "AxisColumn",
        "BoxGrid",
        "DensityAccumulator",
        "DensitySeries",
        "GaussianField",
        "Measure",
        "WindowMean",
        "as_complex",
        "axis_density",
        "box_density",
        "coarse_grained_density",
        "probe_density",
    ],
    "beverloo": ["BeverlooFit", "beverloo_law", "fit_beverloo", "fit_beverloo_free"],
    "discharge": ["RateFit", "cumulative_outflow", "discharge_rate"],
    "holes": [
        "HoleSummary",
        "Holes",
        "detect_holes",
        "pattern_contrast",
        "relative_dip",
        "summarise",
    ],
    "kinematic": ["AxisFlow", "axis_flow", "box_flux", "kinematic_speed"],
    "steady": ["Steady", "mser_truncation", "steady_window"],
    "spectrum": [
        "Band",
        "Curvature",
        "SlopeFit",
        "Spectrum",
        "crossing_rate",
        "cutoffs",
        "fit_slope",
        "loglog_curvature",
        "loglog_fit",
        "measurement_tilt",
        "power_spectrum",
        "propose_band",
        "shot_noise_density",
        "shot_noise_psd",
        "shot_noise_spectrum",
    ],
}
_MODULE_OF = {name: module for module, names in _WHERE.items() for name in names}
__all__ = sorted(_MODULE_OF)


def __getattr__(name: str) -> Any:
    if name not in _MODULE_OF:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_MODULE_OF[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
