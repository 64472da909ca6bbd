"""Rolling resistance: a torque against the relative rotation of two partners in contact,
the 2D form of LAMMPS's rolling models. A force-law plugin like the others, off unless a
scene lists it under ``[forces.rolling_resistance]``; it needs ``[rotation]``.

With omega_r = omega_i - omega_j (a wall's omega is 0) and the rolling radius R =
r_i r_j / (r_i + r_j) (r_i against a flat line wall), the torque on i (its reaction on j) is::

    T_r = -mu_r R |F_n| sign(omega_r) - gamma_r m_eff R^2 omega_r,

a constant torque, the classic rolling friction of a surface that gives under the contact,
and an optional viscous one. The constant part is bounded by ``m_eff R^2 |omega_r| / dt``, the
torque that would stop the relative rotation within one step: it is the constant one above
``|omega_r| = mu_r |F_n| dt / (m_eff R)`` (1e-3 rad/s for a resting d0 disc at dt = 1e-4 s) and
below it lets a disc come to rest instead of rocking by a step's torque each step.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from granflow import ContactBatch, ForceLaw
from granflow.params import Param, declare, non_negative_real


class RollingResistance(ForceLaw):
    """``T_r = -mu_r R |F_n| sign(omega_r) - gamma_r m_eff R^2 omega_r`` on each contact (see
    the module); ``mu_r`` dimensionless, ``gamma_r`` in 1/s."""

    phase = "tangential"  # after the normal laws, whose |F_n| it reads
    passive = True  # opposes the relative rotation: takes energy away
    rolling: ClassVar[bool] = True

    @declare(
        mu_r=Param(non_negative_real, "rolling friction: |T_r| = mu_r R |F_n|"),
        gamma_r=Param(
            non_negative_real, "rolling damping: T_r = -gamma_r m_eff R^2 omega_r", "1/s"
        ),
    )
    def __init__(self, mu_r: float, gamma_r: float = 0.0) -> None:
        self.mu_r = mu_r
        self.gamma_r = gamma_r

    def add_forces(self, c: ContactBatch) -> None:
        radius = c.scratch("rolling.radius")
        if c.flat:
            np.multiply(c.d_i, 0.5, out=radius)
        else:  # d_i d_j / (2 (d_i + d_j))
            np.multiply(c.d_i, c.d_j, out=radius)
            np.divide(radius, np.add(c.d_i, c.d_j, out=c.scratch("rolling.work")), out=radius)
            radius *= 0.5
        omega = np.subtract(c.omega_i, c.omega_j, out=c.scratch("rolling.omega"))
        inertia = np.multiply(c.m_touch, radius, out=c.scratch("rolling.inertia"))
        inertia *= radius  # m_eff R^2 where touching, else 0
        constant = np.abs(c.fn, out=c.scratch("rolling.constant"))
        constant *= radius
        constant *= self.mu_r
        bound = np.abs(omega, out=c.scratch("rolling.work"))
        bound *= inertia
        bound /= c.dt
        np.minimum(constant, bound, out=constant)
        np.copysign(constant, omega, out=constant)
        np.subtract(c.tr, constant, out=c.tr)
        if self.gamma_r > 0:
            viscous = np.multiply(inertia, omega, out=inertia)
            viscous *= self.gamma_r
            np.subtract(c.tr, viscous, out=c.tr)

    def damping_rate(self) -> float:
        return self.gamma_r
