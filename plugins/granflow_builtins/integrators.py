"""Integrators: velocity Verlet (default), semi-implicit Euler, Gear's fifth order."""

from __future__ import annotations

import numpy as np

from granflow import Integrator
from granflow.state import ParticleState


class VelocityVerlet(Integrator):
    """Kick-drift-kick. Forces see the half-step velocity (x_new - x_old) / dt, which keeps
    the Cundall spring's integral consistent with the actual displacement. Second order;
    stable for omega dt < 2."""

    stability_limit = 2.0
    moves_after_forces = False

    def before_forces(self, state: ParticleState, dt: float) -> None:
        work = state.scratch("integrator")
        state.vel += np.multiply(0.5 * dt, state.acc, out=work)
        state.pos += np.multiply(dt, state.vel, out=work)

    def after_forces(self, state: ParticleState, dt: float) -> None:
        state.vel += np.multiply(0.5 * dt, state.acc, out=state.scratch("integrator"))

    def spin_before_forces(self, state: ParticleState, dt: float) -> None:
        state.omega += np.multiply(0.5 * dt, state.alpha, out=state.scratch("spin", np.float64))

    def spin_after_forces(self, state: ParticleState, dt: float) -> None:
        state.omega += np.multiply(0.5 * dt, state.alpha, out=state.scratch("spin", np.float64))


class SemiImplicitEuler(Integrator):
    """Symplectic Euler: forces at (x_n, v_n), then v += a dt, x += v dt. First order,
    the cheapest; stable for omega dt < 2."""

    stability_limit = 2.0

    def before_forces(self, state: ParticleState, dt: float) -> None:
        pass

    def after_forces(self, state: ParticleState, dt: float) -> None:
        work = state.scratch("integrator")
        state.vel += np.multiply(dt, state.acc, out=work)
        state.pos += np.multiply(dt, state.vel, out=work)

    def spin_before_forces(self, state: ParticleState, dt: float) -> None:
        pass

    def spin_after_forces(self, state: ParticleState, dt: float) -> None:
        state.omega += np.multiply(dt, state.alpha, out=state.scratch("spin", np.float64))


class Gear5(Integrator):
    """Gear's fifth-order predictor-corrector for second-order equations (six values:
    x, v dt, a dt^2/2, and the scaled 3rd-5th derivatives), the method of the paper's
    time, with the corrector coefficients for velocity-dependent forces (3/16, ...).
    Accurate per step but conditionally stable only for small steps: one step's amplification
    factor exceeds 1 from omega dt = 0.313, and a damped particle grows from rate dt = 0.17
    (both measured in tests/test_stability_extremes.py). The spins take the same scheme one
    order down (omega, alpha dt^2/2, ...: no angle is kept, none being needed)."""

    stability_limit = 0.3
    damping_limit = 0.165
    COEFFS = (3.0 / 16.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0)

    def bind(self, state: ParticleState, dt: float) -> None:
        for k in (2, 3, 4, 5):
            state.add_column(f"gear_r{k}", complex)
            if state.spinning:
                state.add_column(f"gear_w{k}", float)
        self._started = False

    def before_forces(self, state: ParticleState, dt: float) -> None:
        r2, r3, r4, r5 = (state.column(f"gear_r{k}") for k in (2, 3, 4, 5))
        if not self._started:
            r2[:] = (0.5 * dt * dt) * state.acc
            if state.spinning:
                state.column("gear_w2")[:] = (0.5 * dt * dt) * state.alpha
            self._started = True
        state.pos += dt * state.vel + r2 + r3 + r4 + r5
        state.vel += (2.0 * r2 + 3.0 * r3 + 4.0 * r4 + 5.0 * r5) / dt
        r2 += 3.0 * r3 + 6.0 * r4 + 10.0 * r5
        r3 += 4.0 * r4 + 10.0 * r5
        r4 += 5.0 * r5

    def checkpoint_state(self) -> dict[str, bool]:
        return {"started": self._started}

    def restore_state(self, saved: dict[str, bool]) -> None:
        self._started = bool(saved["started"])

    def after_forces(self, state: ParticleState, dt: float) -> None:
        r2, r3, r4, r5 = (state.column(f"gear_r{k}") for k in (2, 3, 4, 5))
        c0, c1, _, c3, c4, c5 = self.COEFFS
        delta = (0.5 * dt * dt) * state.acc - r2
        state.pos += c0 * delta
        state.vel += (c1 / dt) * delta
        r2 += delta
        r3 += c3 * delta
        r4 += c4 * delta
        r5 += c5 * delta

    def spin_before_forces(self, state: ParticleState, dt: float) -> None:
        w2, w3, w4, w5 = (state.column(f"gear_w{k}") for k in (2, 3, 4, 5))
        state.omega += (2.0 * w2 + 3.0 * w3 + 4.0 * w4 + 5.0 * w5) / dt
        w2 += 3.0 * w3 + 6.0 * w4 + 10.0 * w5
        w3 += 4.0 * w4 + 10.0 * w5
        w4 += 5.0 * w5

    def spin_after_forces(self, state: ParticleState, dt: float) -> None:
        w2, w3, w4, w5 = (state.column(f"gear_w{k}") for k in (2, 3, 4, 5))
        _, c1, _, c3, c4, c5 = self.COEFFS
        delta = (0.5 * dt * dt) * state.alpha - w2
        state.omega += (c1 / dt) * delta
        w2 += delta
        w3 += c3 * delta
        w4 += c4 * delta
        w5 += c5 * delta
