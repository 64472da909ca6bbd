"""The energy budget of a run: how the in-run check tells speed gained by falling from speed
gained from an integration that has gone unstable.

Dashpots and friction only remove energy and repulsive contacts only give back what they were
given, so the kinetic plus gravitational energy of the particles in play can never exceed
what they had when the budget was taken, plus the elastic energy then stored in the contacts,
plus what sources brought in since, less what sinks took out. A free fall keeps its energy
at any speed and is never flagged; an integrator that pumps energy into contacts too stiff
or too damped for its dt is. The check runs at the stability-check steps only: a few numpy
reductions over the particle arrays.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .contacts import ContactBatch
from .state import ParticleState

# Energy gained past this share of the largest kinetic energy the particles have had (at the
# checks) is a runaway: integration errors of resolved collisions stay far below it (a few
# 1e-3 of a collision's energy), an unstable contact passes it within a few dozen steps.
RUNAWAY_SHARE = 0.1
ROUNDING = 1e-9  # of the energies summed: a difference below it is rounding


def kinetic(state: ParticleState) -> float:
    """Kinetic energy of the particles in play, their spin's included where they spin."""
    energy = 0.5 * float(np.dot(state.mass * state.alive, np.abs(state.vel) ** 2))
    return energy + spin_energy(state, state.alive)


def spin_energy(state: ParticleState, which: np.ndarray) -> float:
    """I omega^2 / 2 of the particles ``which`` (a mask or indices); 0 without rotation."""
    if not state.spinning:
        return 0.0
    omega = state.omega[which]
    return 0.5 * float(np.dot(omega / state.inv_inertia[which], omega))


def potential(state: ParticleState, gravity: float) -> float:
    """Gravitational energy m g y of the particles in play (zero at y = 0)."""
    return gravity * float(np.dot(state.mass * state.alive, state.pos.imag))


def magnitude(state: ParticleState, gravity: float) -> float:
    """The sum of the magnitudes of the particles' energies, which rounding is relative to."""
    m = state.mass * state.alive
    energy = np.dot(m, 0.5 * np.abs(state.vel) ** 2 + gravity * np.abs(state.pos.imag))
    return float(energy) + spin_energy(state, state.alive)


def stored(groups: Iterable[ContactBatch]) -> float:
    """A bound on the elastic energy the contacts hold: the sum of fn xi, at least the work
    of any repulsive normal force that grows with the overlap (2 and 2.5 times the energy of
    Hooke's and Hertz's laws)."""
    return sum(
        float(np.dot(np.abs(g.fn).astype(float), g.xi.astype(float))) for g in groups if g.size
    )


@dataclass
class EnergyBudget:
    """The most kinetic plus gravitational energy the particles may hold (``allowed``), the
    largest kinetic energy seen at the checks, and the magnitude of the energies counted."""

    allowed: float
    peak_kinetic: float
    scale: float

    @classmethod
    def take(
        cls, state: ParticleState, gravity: float, groups: Iterable[ContactBatch]
    ) -> EnergyBudget:
        """The budget now: the particles' energy and the contacts' stored energy (as of the
        last force evaluation)."""
        elastic = stored(groups)
        energy = kinetic(state) + potential(state, gravity)
        return cls(energy + elastic, kinetic(state), magnitude(state, gravity) + elastic)

    def transfer(
        self, state: ParticleState, index: np.ndarray, gravity: float, sign: float
    ) -> None:
        """Count the energy of particles ``index`` in (sign +1: inserted) or out (-1:
        discharged)."""
        m = state.mass[index]
        v2 = np.abs(state.vel[index]) ** 2
        y = state.pos.imag[index]
        spin = spin_energy(state, index)
        self.allowed += sign * (float(np.dot(m, 0.5 * v2 + gravity * y)) + spin)
        self.scale += float(np.dot(m, 0.5 * v2 + gravity * np.abs(y))) + spin

    def gained(self, state: ParticleState, gravity: float) -> tuple[float, float]:
        """(energy beyond the budget, what it may reach before it is a runaway)."""
        now = kinetic(state)
        self.peak_kinetic = max(self.peak_kinetic, now)
        excess = now + potential(state, gravity) - self.allowed
        tolerance = RUNAWAY_SHARE * self.peak_kinetic
        tolerance += ROUNDING * (self.scale + magnitude(state, gravity))
        return excess, tolerance

    def to_dict(self) -> dict[str, Any]:
        """The budget as JSON numbers, for a checkpoint."""
        return asdict(self)
