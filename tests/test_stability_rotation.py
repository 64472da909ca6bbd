"""Stability limits with rotation: the tangential laws act on a contact's slip, which a
spinning disc changes through its inertia as well as its mass.

A disc on a floor line wall under gravity (a soft Hooke contact, always shut) is given a
sliding speed; its slip v_t + r omega relaxes, under a tangential force F, at the rate
F (1/m + r l / I) = (F/m) (1 + m r l / I), l = r - xi/2: 3.5 times the sliding rate for
sphere inertia, 3 times for a disc's. A tangential spring k_s oscillates at
sqrt((k_s/m) (1 + m r l / I)) and a viscous shear gamma_s relaxes the slip at
gamma_s (1 + m r l / I). The limits are measured by bisection, as
``test_stability_extremes`` measures them without rotation: a run is unstable when the
slip grows past its start or turns non-finite within 1,200 steps.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from test_stability_extremes import scene

import granflow
from granflow.rotation import INERTIA

INERTIAS = (None, "disc", "sphere")  # None: no [rotation]
SLIDE = 1e-3  # the disc's starting speed along the floor, d0/s
K_NORMAL = 100.0  # the floor's Hooke spring: static overlap 0.1 d0


def sliding_disc(
    integrator: str, inertia: str | None, dt: float, tangential: dict[str, Any]
) -> granflow.Scene:
    """A d0 disc resting on a floor (Hooke k = 100 under g = 10), sliding at ``SLIDE``,
    the ``tangential`` laws alone on its slip, with ``[rotation]`` of ``inertia``."""
    tables: dict[str, Any] = {
        "scene": {"dt": dt},
        "walls": {"model": "line_wall", "segments": [{"a": [-50.0, 0.0], "b": [50.0, 0.0]}]},
        "particles": {
            "positions": [[0.0, 0.4]],
            "velocities": [[SLIDE, 0.0]],
            "start_overlap": 0.15,
        },
        "forces": {"hooke": {"k": K_NORMAL}, **tangential},
        "integrator": {"name": integrator},
        "stability": {"preflight": "off", "check_every": 10**9},
    }
    if inertia is not None:
        tables["rotation"] = {"inertia": inertia}
    return scene(**tables)


def slip_grows(sc: granflow.Scene, steps: int = 1200) -> bool:
    """True when the disc's slip (the larger of its sliding speed and its spin at its
    radius) grows by more than 1.5x from the first to the last quarter of the run, passes
    ten times its start (past it the disc leaves the floor, and the growth stops), or turns
    non-finite: ``test_stability_extremes.grows`` for the slip. A stable symplectic Euler
    oscillation swings to 1 / sqrt(1 - (omega dt / 2)^2) times its start, 7 at 1.98."""
    sim = granflow.Simulation(sc)
    sim.start()
    r = 0.5 * float(sim.state.diam[0])
    slip = []
    for _ in range(steps):
        sim.run(1)
        speed = abs(complex(sim.state.vel[0]).real)
        slip.append(max(speed, abs(float(sim.state.omega[0])) * r if sim.state.spinning else 0.0))
    a = np.asarray(slip)
    quarter = steps // 4
    if not np.isfinite(a).all() or a.max() > 10 * SLIDE:
        return True
    return bool(a[-quarter:].max() > 1.5 * a[:quarter].max())


def spinning_disc(integrator: str, inertia: str, gamma_r_dt: float) -> granflow.Simulation:
    """The disc at rest on the floor, spinning at SLIDE / r, a rolling damping of
    gamma_r = gamma_r_dt / dt alone on its spin (mu_r = 0), started."""
    dt = 2e-4
    laws = {"rolling_resistance": {"mu_r": 0.0, "gamma_r": gamma_r_dt / dt}}
    sim = granflow.Simulation(sliding_disc(integrator, inertia, dt, laws))
    sim.start()
    sim.state.vel[0] = 0.0
    sim.state.omega[0] = SLIDE / 0.5
    return sim


def rolling_limit(integrator: str, inertia: str) -> float:
    """Largest gamma_r dt (within 1 %) at which the spinning disc's spin does not grow."""
    lo, hi = 0.02, 4.0
    while hi - lo > 0.01 * lo:
        mid = 0.5 * (lo + hi)
        sim = spinning_disc(integrator, inertia, mid)
        spin = []
        for _ in range(1200):
            sim.run(1)
            spin.append(abs(float(sim.state.omega[0])))
        a = np.asarray(spin)
        grew = not np.isfinite(a).all() or a[-300:].max() > 1.5 * a[:300].max()
        lo, hi = (lo, mid) if grew else (mid, hi)
    return lo


def shear_limit(integrator: str, inertia: str | None) -> float:
    """Largest gamma_s dt (within 1 %) at which the sliding disc's slip does not grow."""
    dt = 2e-4
    lo, hi = 0.02, 4.0
    while hi - lo > 0.01 * lo:
        mid = 0.5 * (lo + hi)
        sc = sliding_disc(integrator, inertia, dt, {"viscous_shear": {"gamma_s": mid / dt}})
        lo, hi = (lo, mid) if slip_grows(sc) else (mid, hi)
    return lo


def spring_limit(integrator: str, inertia: str | None, k_s: float = 1e5) -> float:
    """Largest sqrt(k_s / m) dt (within 1 %) at which the disc on an uncapped Cundall
    spring (mu = 1e6) does not grow."""
    lo, hi = 0.02, 4.0
    omega = math.sqrt(k_s)  # the disc's mass is 1
    while hi - lo > 0.01 * lo:
        mid = 0.5 * (lo + hi)
        laws = {"cundall": {"k_s": k_s, "mu": 1e6}}
        sc = sliding_disc(integrator, inertia, mid / omega, laws)
        lo, hi = (lo, mid) if slip_grows(sc) else (mid, hi)
    return lo


def preflight_limits(integrator: str, inertia: str | None) -> tuple[float, float]:
    """The pre-flight's dt_limit for the sliding disc, as gamma_s dt (viscous shear of
    gamma_s = 100) and as sqrt(k_s / m) dt (Cundall, k_s = 1e5)."""
    shear = sliding_disc(integrator, inertia, 2e-4, {"viscous_shear": {"gamma_s": 100.0}})
    spring = sliding_disc(integrator, inertia, 2e-4, {"cundall": {"k_s": 1e5, "mu": 1e6}})
    shear_dt = granflow.Simulation(shear).preflight.dt_limit
    spring_dt = granflow.Simulation(spring).preflight.dt_limit
    return 100.0 * shear_dt, math.sqrt(1e5) * spring_dt


# Measured (1 % bisection), gamma_s dt and sqrt(k_s / m) dt; the static overlap of 0.1 d0
# makes m r l / I 1.8 (disc) and 2.25 (sphere):
#   velocity Verlet      no rotation 1.99, 1.99; disc 0.716, 1.19; sphere 0.615, 1.11
#   semi-implicit Euler  no rotation 1.99, 1.90; disc 0.712, 1.17; sphere 0.615, 1.08
#   gear5                no rotation 0.165, 0.572; disc 0.0589, 0.341; sphere 0.0506, 0.317
def slip_factor(inertia: str | None) -> float:
    """1 + m r l / I for the sliding disc (1 without rotation)."""
    if inertia is None:
        return 1.0
    r, xi = 0.5, 10.0 / K_NORMAL
    return 1.0 + r * (r - 0.5 * xi) / (INERTIA[inertia] * r * r)


@pytest.mark.parametrize("inertia", INERTIAS)
@pytest.mark.parametrize("integrator", ["velocity_verlet", "semi_implicit_euler", "gear5"])
def test_shear_limit_with_rotation_is_within_the_preflight(
    integrator: str, inertia: str | None
) -> None:
    """A viscous shear relaxes a spinning disc's slip 1 + m r l / I times faster: the
    measured gamma_s dt limit falls by that factor (within 2 %), and the pre-flight's limit
    is never more optimistic than the measured one and within its dense-packing factor
    (3, and the 1 + m r^2 / I it takes against 1 + m r l / I) of it."""
    measured = shear_limit(integrator, inertia)
    unspun = {"velocity_verlet": 2.0, "semi_implicit_euler": 2.0, "gear5": 0.165}[integrator]
    assert measured == pytest.approx(unspun / slip_factor(inertia), rel=0.02)
    estimate = preflight_limits(integrator, inertia)[0]
    assert estimate <= 1.02 * measured, (measured, estimate)
    assert estimate >= measured / 3.6, (measured, estimate)


@pytest.mark.parametrize("inertia", INERTIAS)
@pytest.mark.parametrize("integrator", ["velocity_verlet", "semi_implicit_euler", "gear5"])
def test_spring_limit_with_rotation_is_within_the_preflight(
    integrator: str, inertia: str | None
) -> None:
    """A Cundall spring on a spinning disc's slip oscillates sqrt(1 + m r l / I) times
    faster; the pre-flight's limit is never more optimistic than the measured one."""
    measured = spring_limit(integrator, inertia)
    if integrator == "velocity_verlet":
        assert measured == pytest.approx(2.0 / math.sqrt(slip_factor(inertia)), rel=0.02)
    estimate = preflight_limits(integrator, inertia)[1]
    assert estimate <= 1.02 * measured, (measured, estimate)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the unstable runs overflow
@pytest.mark.parametrize("inertia", ["disc", "sphere"])
def test_rolling_damping_limit_is_within_the_preflight(inertia: str) -> None:
    """A rolling damping gamma_r on a disc spinning against a wall (R = r, m_eff = m) slows
    the spin at gamma_r m r^2 / I: velocity Verlet holds to gamma_r dt = 2 I / (m r^2)
    (1.0 for a disc, 0.8 for a sphere), and the pre-flight, which counts the law's rate
    m r^2 / I times, stays below."""
    measured = rolling_limit("velocity_verlet", inertia)
    assert measured == pytest.approx(2.0 * INERTIA[inertia], rel=0.02)
    sim = spinning_disc("velocity_verlet", inertia, 0.1)
    estimate = 0.1 * sim.preflight.dt_limit / sim.dt  # gamma_r dt at the pre-flight's limit
    assert estimate <= 1.02 * measured, (measured, estimate)
    assert estimate == pytest.approx(2.0 * INERTIA[inertia] / 3.0)  # the dense factor 3
