"""The paper's force laws (Ristow & Herrmann 1994, eqs. 1a-2c) and a linear spring.

Conventions (see ``granflow.ContactBatch``): ``fn`` is the normal force on particle i
pushing it away from its partner (repulsive > 0); ``ft`` is the tangential force on i along
t = i n; xi is the overlap; vn, vt the normal and tangential parts of v_i - v_j. The laws
write into ``fn`` and ``ft`` in place, as ufuncs with ``out=`` (``np.add(c.fn, f, out=c.fn)``
is ``c.fn += f`` without assigning the attribute back: one call less a step).
"""

from __future__ import annotations

import numpy as np

from granflow import ContactBatch, ForceLaw
from granflow.params import Param, boolean, declare, non_negative_real, positive_real

HERTZ_TIME = 3.2181  # head-on Hertz contact time is 3.2181 (m_eff / Y)^(2/5) v^(-1/5)


class Hertz(ForceLaw):
    """Eq. (1a): F_n = Y xi^(3/2). ``Y`` in force / length^(3/2) (paper: 1e6)."""

    phase = "normal"
    passive = True  # a repulsive spring: stores energy

    @declare(Y=Param(positive_real, "Hertz modulus: F_n = Y xi^(3/2)", "force/length^1.5"))
    def __init__(self, Y: float) -> None:  # noqa: N803 - the paper's symbol
        self.Y = Y

    def add_forces(self, c: ContactBatch) -> None:
        f = np.sqrt(c.xi, out=c.scratch("hertz"))  # Y (xi sqrt(xi)), in place
        f *= c.xi
        f *= self.Y
        np.add(c.fn, f, out=c.fn)

    def collision_scales(self, m_eff: float, speed: float) -> tuple[float, float]:
        t_c = HERTZ_TIME * (m_eff / self.Y) ** 0.4 * speed**-0.2
        xi_max = (1.25 * m_eff * speed**2 / self.Y) ** 0.4
        return t_c, 1.5 * self.Y * np.sqrt(xi_max)


class Hooke(ForceLaw):
    """A linear spring, F_n = k xi: the usual alternative to Hertz (contact time
    pi sqrt(m_eff / k), independent of speed)."""

    phase = "normal"
    passive = True  # a repulsive spring: stores energy

    @declare(k=Param(positive_real, "spring stiffness: F_n = k xi", "force/length"))
    def __init__(self, k: float) -> None:
        self.k = k

    def add_forces(self, c: ContactBatch) -> None:
        np.add(c.fn, np.multiply(c.xi, self.k, out=c.scratch("hooke")), out=c.fn)

    def collision_scales(self, m_eff: float, speed: float) -> tuple[float, float]:
        return np.pi * np.sqrt(m_eff / self.k), self.k


class NormalDashpot(ForceLaw):
    """Eq. (1b): F_n += gamma m_eff v_n, ``gamma`` in 1/s (paper: 100 or 500 Hz).

    As in the paper, the total normal force may turn attractive while the contact
    unloads; ``clip = true`` clips the total normal force at zero instead (the law then
    runs in the "normal_cap" phase, after every other normal law).
    """

    phase = "normal"
    passive = True  # a dashpot: takes energy away

    @declare(
        gamma=Param(non_negative_real, "damping rate: F_n += gamma m_eff v_n", "1/s"),
        clip=Param(boolean, "clip the total normal force at zero (no attraction)"),
    )
    def __init__(self, gamma: float, clip: bool = False) -> None:
        self.gamma = gamma
        self.clip = clip
        if self.clip:
            self.phase = "normal_cap"

    def add_forces(self, c: ContactBatch) -> None:
        f = np.multiply(c.m_touch, c.vn, out=c.scratch("normal_dashpot"))
        f *= self.gamma
        np.add(c.fn, f, out=c.fn)
        if self.clip:
            np.maximum(c.fn, 0.0, out=c.fn)

    def damping_rate(self) -> float:
        return self.gamma


class ViscousShear(ForceLaw):
    """Eq. (2a): F_t = -gamma_s m_eff v_t, ``gamma_s`` in 1/s (paper: 0 to 500 Hz)."""

    phase = "tangential"
    passive = True  # takes energy away

    @declare(gamma_s=Param(non_negative_real, "shear damping: F_t = -gamma_s m_eff v_t", "1/s"))
    def __init__(self, gamma_s: float) -> None:
        self.gamma_s = gamma_s

    def add_forces(self, c: ContactBatch) -> None:
        f = np.multiply(c.m_touch, c.vt, out=c.scratch("viscous_shear"))
        f *= self.gamma_s
        np.subtract(c.ft, f, out=c.ft)

    def damping_rate(self) -> float:
        return self.gamma_s


class Cundall(ForceLaw):
    """Eqs. (2b, 2c): the Cundall-Strack static-friction spring with a Coulomb cap.

    A spring of stiffness ``k_s`` (force / length) is created when a contact begins and
    stretched by the tangential displacement, delta_s += v_t dt; it is removed when the
    contact ends. The tangential force (this spring plus every tangential law before it)
    is capped at ``mu`` ``|F_n|``, the sign taken from the sum; at the cap the spring is
    rescaled to match the capped force. In 2D the spring is one scalar along the current
    tangent, so keeping it on the tangent needs no rotation.
    """

    phase = "tangential_cap"
    passive = True  # a spring capped by Coulomb: stores energy, the cap takes it away
    history = ("delta_s",)

    @declare(
        k_s=Param(positive_real, "tangential spring stiffness: F_t = -k_s delta_s", "force/length"),
        mu=Param(non_negative_real, "Coulomb friction coefficient: |F_t| <= mu |F_n|"),
    )
    def __init__(self, k_s: float, mu: float) -> None:
        self.k_s = k_s
        self.mu = mu

    def add_forces(self, c: ContactBatch) -> None:
        spring = c.history["delta_s"]
        work = c.scratch("cundall.work")
        spring += np.multiply(c.vt, c.dt, out=work)
        spring *= c.touch_t
        others = c.ft
        total = np.multiply(spring, self.k_s, out=c.scratch("cundall.total"))
        np.subtract(others, total, out=total)
        cap = np.abs(c.fn, out=work)
        cap *= self.mu
        np.minimum(total, cap, out=total)
        np.maximum(total, np.negative(cap, out=cap), out=total)
        # where the cap bit, the spring takes the length that gives the capped force; elsewhere
        # this gives back the same length (to rounding)
        np.divide(np.subtract(others, total, out=work), self.k_s, out=spring)
        np.copyto(others, total)  # the total replaces the others' share in c.ft

    def collision_scales(self, m_eff: float, speed: float) -> tuple[float, float]:
        """The spring's own period and stiffness: a tangential oscillation an explicit
        scheme must resolve too (far slower than the normal contact's at the paper's k_s)."""
        return np.pi * np.sqrt(m_eff / self.k_s), self.k_s
