"""The built-in laws' part in ``granflow compare``: named force models, and the head-on
collisions whose outcome is known exactly (``granflow_force_models``,
``granflow_closed_forms``)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from granflow import ForceLaw
from granflow.compare.closed_form import ClosedForm

from .forces import Cundall, Hertz, Hooke, NormalDashpot, ViscousShear

_HERTZ = {"hertz": {"Y": 1e6}}
_DASHPOT = {"normal_dashpot": {"gamma": 500.0}}
_SHEAR = {"viscous_shear": {"gamma_s": 100.0}}
_CUNDALL = {"cundall": {"k_s": 1000.0, "mu": 0.5}}
# Hooke's k = 2e5 gives about the Hertz contact time of a fig1 impact (3.5 ms against 3.3).
_HOOKE = {"hooke": {"k": 2e5}}

MODELS: dict[str, dict[str, Any]] = {
    "paper": {"forces": {**_HERTZ, **_DASHPOT, **_SHEAR, **_CUNDALL}},  # the paper's scenes
    "hooke": {"forces": _HOOKE},
    "hooke+dashpot": {"forces": {**_HOOKE, **_DASHPOT}},
    "hertz": {"forces": _HERTZ},
    "hertz+dashpot": {"forces": {**_HERTZ, **_DASHPOT}},
    "hertz+dashpot+shear": {"forces": {**_HERTZ, **_DASHPOT, **_SHEAR}},
}

# t_c = 2 (xi_max / v) B, B = int_0^1 (1 - u^(5/2))^(-1/2) du, xi_max = (5 m v^2 / 4 Y)^(2/5)
_HERTZ_INTEGRAL = math.gamma(1.4) * math.sqrt(math.pi) / math.gamma(0.9)


def _acting_head_on(laws: Sequence[ForceLaw]) -> list[ForceLaw]:
    """The laws that act in a head-on collision: the tangential ones see no sliding."""
    return [law for law in laws if not isinstance(law, ViscousShear | Cundall)]


def head_on(laws: Sequence[ForceLaw], m_eff: float, speed: float) -> ClosedForm | None:
    """Elastic Hertz (t_c = 3.21807 (m_eff / Y)^(2/5) v^(-1/5), e = 1), elastic Hooke
    (t_c = pi sqrt(m_eff / k), e = 1) and Hooke with an unclipped dashpot (the damped
    oscillator: t_c = pi / omega, e = exp(-gamma t_c / 2), omega^2 = k / m_eff -
    gamma^2 / 4, if it is underdamped); None for any other set of laws."""
    acting = _acting_head_on(laws)
    if len(acting) == 1 and isinstance(acting[0], Hertz):
        xi_max = (1.25 * m_eff * speed**2 / acting[0].Y) ** 0.4
        return ClosedForm(2.0 * xi_max / speed * _HERTZ_INTEGRAL, 1.0, conserves_energy=True)
    springs = [law for law in acting if isinstance(law, Hooke)]
    dashpots = [law for law in acting if isinstance(law, NormalDashpot) and not law.clip]
    if len(springs) != 1 or len(springs) + len(dashpots) != len(acting) or len(dashpots) > 1:
        return None
    omega0_sq = springs[0].k / m_eff
    beta = 0.5 * dashpots[0].gamma if dashpots else 0.0
    if beta * beta >= omega0_sq:
        return None  # overdamped: the discs never part in the linear model
    t_c = math.pi / math.sqrt(omega0_sq - beta * beta)
    return ClosedForm(t_c, math.exp(-beta * t_c), conserves_energy=not dashpots)
