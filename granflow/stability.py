"""The pre-flight stability estimate (the in-run checks for NaN, overlap, runaway energy and
speed are ``granflow.checks``, the energy budget ``granflow.energy``).

Before a run the force laws report the collision time and peak stiffness of a head-on
impact at the scene's characteristic speed (free fall over its height, or its fastest
particle); from them come the steps per collision and the integrator's stable dt.

With rotation a tangential law acts on the slip v_t + r omega, which a force changes through
the inertia as well as the mass: its stiffness and damping count 1 + m r^2 / I times (the
slip of a disc against a wall; 3.5 for spheres' inertia, 3 for discs'), and a rolling law's
damping, on the spin alone, m r^2 / I times.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from .interfaces import ForceLaw, Integrator
from .numbers import apart, over

MIN_STEPS_PER_COLLISION = 10.0
LIMIT_MARGIN = 0.8  # the suggested dt stays 20 % below the estimated stable limit
# A particle in a dense packing feels the dashpots of six contacts, each with m_eff = m / 2
# (equal neighbours): its damping rate is three times one law's rate.
DENSE_DAMPING_FACTOR = 3.0


@dataclass
class Preflight:
    """What the estimate found; ``fatal`` when the run clearly cannot be stable."""

    speed: float
    m_eff: float
    collision_time: float | None = None
    steps_per_collision: float | None = None
    dt_limit: float | None = None
    suggested_dt: float | None = None
    suggested_basis: str = ""
    warnings: list[str] = field(default_factory=list)
    fatal: str | None = None


def estimate(
    laws: Sequence[ForceLaw],
    integrator: Integrator,
    dt: float,
    m_eff: float,
    speed: float,
    inertia: float | None = None,
) -> Preflight:
    """Steps per collision and stable dt for the given laws at impact ``speed``: the elastic
    limit ``stability_limit / omega`` and the damping limit ``damping_limit / (3 gamma)``
    of the integrator, whichever is smaller; ``inertia`` is I / (m r^2) where the
    particles spin (None: they do not)."""
    report = Preflight(speed=speed, m_eff=m_eff)
    for law in laws:
        overrides = (
            type(law).collision_scales is not ForceLaw.collision_scales
            or type(law).damping_rate is not ForceLaw.damping_rate
        )
        if not overrides:
            report.warnings.append(
                f"the pre-flight cannot see {type(law).__name__}: it defines neither "
                "collision_scales nor damping_rate, so its stiffness and damping are not "
                "in the stable-dt estimate"
            )
        if not law.passive:
            report.warnings.append(
                f"the energy check cannot see {type(law).__name__}: it does not declare "
                "passive = True (that it only stores energy in repulsive contacts or takes "
                "it away), so this run is not checked for runaway energy"
            )
    scales = [(s, law) for law in laws if (s := law.collision_scales(m_eff, speed)) is not None]
    limits: list[float] = []
    if scales:
        t_c = min(s[0] for s, _ in scales)
        stiffness = sum(s[1] * slip_factor(law, inertia) for s, law in scales)
        report.collision_time = t_c
        report.steps_per_collision = t_c / dt
        omega = math.sqrt(stiffness / m_eff)
        limits.append(integrator.stability_limit / omega)
    rates = (law.damping_rate() * slip_factor(law, inertia) for law in laws)
    rate = DENSE_DAMPING_FACTOR * max(rates, default=0.0)
    if rate > 0:
        limits.append(integrator.damping_limit / rate)
    if limits:
        report.dt_limit = min(limits)
        report.suggested_dt = LIMIT_MARGIN * report.dt_limit
        report.suggested_basis = (
            f"the estimated stable limit {report.dt_limit:.3g} less a "
            f"{100 * (1 - LIMIT_MARGIN):.0f} % margin"
        )
        if report.collision_time is not None:
            resolved = report.collision_time / MIN_STEPS_PER_COLLISION
            if resolved < report.suggested_dt:
                report.suggested_dt = resolved
                report.suggested_basis = (
                    f"{MIN_STEPS_PER_COLLISION:.0f} steps per collision at impact speed "
                    f"{speed:.3g}, within {report.suggested_basis}"
                )
    if report.dt_limit is not None and dt > report.dt_limit:
        shown, limit = apart(dt, report.dt_limit)
        report.fatal = (
            f"dt = {shown} exceeds the estimated stable limit {limit} (by "
            f"{over(dt, report.dt_limit)}) of {type(integrator).__name__} at impact speed "
            f"{speed:.3g}"
        )
    elif report.steps_per_collision is not None and report.suggested_dt is not None:
        # (both are set together: a collision time gives a stable limit)
        if report.steps_per_collision < MIN_STEPS_PER_COLLISION:
            steps, wanted = apart(report.steps_per_collision, MIN_STEPS_PER_COLLISION)
            suggested, present = apart(report.suggested_dt, dt)
            report.warnings.append(
                f"only {steps} steps per collision at impact speed {speed:.3g} (want >= "
                f"{wanted}); suggested dt <= {suggested} instead of {present} "
                f"({report.suggested_basis})"
            )
    return report


def slip_factor(law: ForceLaw, inertia: float | None) -> float:
    """How much faster ``law`` acts with rotation of I / (m r^2) = ``inertia``: 1 + m r^2 / I
    for a tangential law (on the slip: the mass and the spin at the radius), m r^2 / I for a
    rolling one (on the spin alone), 1 for a normal law or without rotation."""
    if inertia is None or not law.phase.startswith("tangential"):
        return 1.0
    return 1.0 / inertia if law.rolling else 1.0 + 1.0 / inertia
