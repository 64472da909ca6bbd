"""Rotation, when a scene asks for it with a ``[rotation]`` table: each disc's angular
velocity omega (a scalar in 2D) and the torques of the tangential forces that turn it.

``inertia = "disc"`` gives I = m r^2 / 2, ``"sphere"`` I = 2 m r^2 / 5; the default follows
``particles.mass_law`` (the bodies whose mass it weighs). Without the table nothing of this
exists: no angular arrays, no work in the step.

The lever arms are those of LAMMPS's ``pair_style granular``, which granflow's export
writes (``pair gran/*`` uses r for both): a tangential force F_t turns each partner with
the torque l F_t, l = r - xi/2 the distance from its centre to the middle of the overlap,
and the slip adds each partner's spin at its radius, v_t = (v_i - v_j).t + r_i omega_i +
r_j omega_j. The two torque arms add up to the distance of the centres, so a pair's angular
momentum, orbital plus spin, is conserved exactly; the slip's arms make an exported run
follow LAMMPS's to rounding. The price, LAMMPS's too, is that F_t's power on the pair is
F_t (v_t - (xi/2) (omega_i + omega_j)) rather than F_t v_t: a share xi / (2 r) (1e-3 at the
paper's overlaps) of the spins' part is not counted as the friction's. The same arms serve
wall discs (which never spin) and exact line walls.

The slip is added to ``vt`` by the contact groups as they fill their geometry
(``add_slip``); the torques are summed onto the particles through a second incidence
matrix of the group (``+1`` at both partners: the torque of a tangential force has the same
sign on both), as ``torque_sums``, which the engine turns into angular accelerations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .state import ParticleState

if TYPE_CHECKING:
    from .contacts import ContactBatch

INERTIA = {"disc": 0.5, "sphere": 0.4}  # I / (m r^2)


@dataclass(frozen=True)
class Rotation:
    """A scene's ``[rotation]``: the shape whose moment of inertia the particles have."""

    inertia: str

    @property
    def factor(self) -> float:
        """I / (m r^2)."""
        return INERTIA[self.inertia]

    @classmethod
    def of(cls, table: dict[str, Any] | None) -> Rotation | None:
        """The rotation a scene's validated ``[rotation]`` table asks for (None: no table)."""
        return None if table is None else cls(str(table["inertia"]))


def add_slip(c: ContactBatch, omega_all: np.ndarray, two_sided: bool) -> None:
    """Gather the partners' spins into ``c.omega_i`` and ``c.omega_j`` and add them to the
    tangential velocities ``c.vt``: r_i omega_i, and r_j omega_j where ``two_sided``
    (pairs; a line wall is at rest, its ``omega_j`` 0). The radii ``c.r_i``, ``c.r_j`` are
    the group's, set at each rebuild."""
    slip = c.scratch("spin.slip")
    c.omega_i = omega_all.take(c.i, out=c.scratch("spin.omega_i", np.float64), mode="clip")
    np.add(c.vt, np.multiply(c.r_i, c.omega_i, out=slip), out=c.vt)
    c.omega_j = c.scratch("spin.omega_j", np.float64)
    if two_sided:
        omega_all.take(c.j, out=c.omega_j, mode="clip")
        np.add(c.vt, np.multiply(c.r_j, c.omega_j, out=slip), out=c.vt)
    else:
        c.omega_j.fill(0.0)


def torque_sums(c: ContactBatch) -> np.ndarray:
    """Per free particle, sum F_t + i sum (xi F_t - 2 T_r) over its contacts (complex; the
    tangential forces' parts alike for both partners, a rolling torque T_r of ``c.tr`` less
    its reaction): its torque is (d times the real part less the imaginary part) / 2."""
    v = c.scratch("spin.sums", c.complex)
    np.copyto(v.real, c.ft)
    np.multiply(c.ft, c.xi, out=v.imag)
    assert c.spin_incidence is not None
    sums = c.spin_incidence.sum(v)
    if c.rolling_incidence is not None:
        rolling = c.rolling_incidence.sum(c.tr)
        rolling *= 2.0
        sums.imag -= rolling
    return sums


def angular_accelerations(state: ParticleState, sums: np.ndarray | None) -> None:
    """``state.alpha`` = torque / I from the summed ``torque_sums`` of every group (None:
    no contacts)."""
    alpha = state.alpha
    if sums is None:
        alpha.fill(0.0)
        return
    np.multiply(state.diam, sums.real, out=alpha)
    np.subtract(alpha, sums.imag, out=alpha)
    alpha *= 0.5
    np.multiply(alpha, state.inv_inertia, out=alpha)
